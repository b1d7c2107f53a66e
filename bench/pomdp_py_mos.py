"""pomdp_py's own MOS setting, timed: 10x10 grid, 3 objects, 10 obstacles, POUCT depth 10,
1000 simulations per step, histogram belief (OO-POMCP's factored belief), random rollouts.

Usage: python bench/pomdp_py_mos.py [steps] [seed]   (pip install pomdp-py==1.3.5.1)
Prints simulations per second of planning, single thread.
"""
import random
import sys
import time

import pomdp_py
from pomdp_py.problems.multi_object_search.problem import MosOOPOMDP, belief_update
from pomdp_py.problems.multi_object_search.example_worlds import random_world
from pomdp_py.problems.multi_object_search.env.env import make_laser_sensor

steps = int(sys.argv[1]) if len(sys.argv) > 1 else 20
seed = int(sys.argv[2]) if len(sys.argv) > 2 else 1
random.seed(seed)
grid_map, robot_char = random_world(10, 10, 3, 10)
laser = make_laser_sensor(90, (1, 4), 0.5, False)
problem = MosOOPOMDP(robot_char, sigma=0.05, epsilon=0.95, grid_map=grid_map,
                     sensors={robot_char: laser}, prior="uniform", agent_has_map=True)
planner = pomdp_py.POUCT(max_depth=10, discount_factor=0.99, num_sims=1000,
                         exploration_const=1000, rollout_policy=problem.agent.policy_model)
robot_id = problem.agent.robot_id
planning, sims = 0.0, 0
for _ in range(steps):
    t0 = time.perf_counter()
    action = planner.plan(problem.agent)
    planning += time.perf_counter() - t0
    sims += planner.last_num_sims
    problem.env.state_transition(action, execute=True, robot_id=robot_id)
    obs = problem.env.provide_observation(problem.agent.observation_model, action)
    problem.agent.clear_history()
    problem.agent.update_history(action, obs)
    belief_update(problem.agent, action, obs, problem.env.state.object_states[robot_id], planner)
print(f"pomdp_py {pomdp_py.__version__ if hasattr(pomdp_py, '__version__') else '1.3.5.1'}: "
      f"{sims} sims in {planning:.2f} s over {steps} steps: {sims / planning:.0f} sims/s")
