//! Forwarding a model trait's methods to a field, for the models that wrap another (the joint
//! model wraps its one-group factor, a model at a belief wraps its model, a factor forwards
//! its spaces to the domain). Each method's signature is written once, here.

/// `forward!(field: method, ...)` inside an `impl` of [`super::Pomdp`], [`super::Explicit`] or
/// [`super::Generative`] writes each named method as a call of the same method on
/// `self.field`, which may be of another type with a method of that name and signature (an
/// [`super::object::ObjectDomain`] for the spaces).
macro_rules! forward {
    ($f:ident: $($method:ident),+ $(,)?) => {
        $( $crate::model::forward::forward!(@ $f $method); )+
    };
    (@ $f:ident num_actions) => {
        fn num_actions(&self) -> usize {
            self.$f.num_actions()
        }
    };
    (@ $f:ident discount) => {
        fn discount(&self) -> f64 {
            self.$f.discount()
        }
    };
    (@ $f:ident action_name) => {
        fn action_name(&self, a: $crate::model::ActionId) -> String {
            self.$f.action_name(a)
        }
    };
    (@ $f:ident expected_reward) => {
        fn expected_reward(&self, s: &Self::State, a: $crate::model::ActionId) -> f64 {
            self.$f.expected_reward(s, a)
        }
    };
    (@ $f:ident transitions) => {
        fn transitions(
            &self,
            s: &Self::State,
            a: $crate::model::ActionId,
            out: &mut Vec<(Self::State, f64)>,
        ) {
            self.$f.transitions(s, a, out)
        }
    };
    (@ $f:ident observations) => {
        fn observations(
            &self,
            a: $crate::model::ActionId,
            next: &Self::State,
            out: &mut Vec<(Self::Obs, f64)>,
        ) {
            self.$f.observations(a, next, out)
        }
    };
    (@ $f:ident observation_space) => {
        fn observation_space(&self, a: $crate::model::ActionId) -> Vec<Self::Obs> {
            self.$f.observation_space(a)
        }
    };
    (@ $f:ident observation_count) => {
        fn observation_count(&self, a: $crate::model::ActionId) -> u64 {
            self.$f.observation_count(a)
        }
    };
    (@ $f:ident initial_distribution) => {
        fn initial_distribution(&self, out: &mut Vec<(Self::State, f64)>) {
            self.$f.initial_distribution(out)
        }
    };
    (@ $f:ident reward_bounds) => {
        fn reward_bounds(&self) -> (f64, f64) {
            self.$f.reward_bounds()
        }
    };
    (@ $f:ident reward_noise) => {
        fn reward_noise(&self) -> Option<$crate::model::RewardNoise> {
            self.$f.reward_noise()
        }
    };
    (@ $f:ident deterministic_transitions) => {
        fn deterministic_transitions(&self) -> bool {
            self.$f.deterministic_transitions()
        }
    };
    (@ $f:ident abstract_state) => {
        fn abstract_state(&self, s: &Self::State, remaining: usize) -> Self::State {
            self.$f.abstract_state(s, remaining)
        }
    };
    (@ $f:ident initial_state) => {
        fn initial_state<R: rand::Rng + ?Sized>(&self, rng: &mut R) -> Self::State {
            self.$f.initial_state(rng)
        }
    };
    (@ $f:ident step) => {
        fn step<R: rand::Rng + ?Sized>(
            &self,
            s: &Self::State,
            a: $crate::model::ActionId,
            rng: &mut R,
        ) -> $crate::model::Step<Self::State, Self::Obs> {
            self.$f.step(s, a, rng)
        }
    };
    (@ $f:ident step_in_place) => {
        fn step_in_place<R: rand::Rng + ?Sized>(
            &self,
            s: &mut Self::State,
            a: $crate::model::ActionId,
            rng: &mut R,
        ) -> (Self::Obs, f64) {
            self.$f.step_in_place(s, a, rng)
        }
    };
    (@ $f:ident is_terminal) => {
        fn is_terminal(&self, s: &Self::State) -> bool {
            self.$f.is_terminal(s)
        }
    };
    (@ $f:ident legal_actions) => {
        fn legal_actions(&self, s: &Self::State, out: &mut Vec<$crate::model::ActionId>) {
            self.$f.legal_actions(s, out)
        }
    };
    (@ $f:ident random_legal_action) => {
        fn random_legal_action<R: rand::Rng + ?Sized>(
            &self,
            s: &Self::State,
            buf: &mut Vec<$crate::model::ActionId>,
            rng: &mut R,
        ) -> Option<$crate::model::ActionId> {
            self.$f.random_legal_action(s, buf, rng)
        }
    };
}

pub(crate) use forward;
