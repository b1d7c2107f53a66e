//! # Policy trees
//!
//! A policy tree of horizon `H` assigns an action to every node at depths `1..H` below a root
//! whose action is fixed (the training set's action). A node is named by its observation history
//! `(o_0, ..., o_{d-1})`; the actions along the path are the tree's own, so a move node has one
//! child and a sense node one child per observation of the factor's model.
//!
//! - [`count`]: the exact number of trees (or its log10).
//! - [`enumerate`]: every tree, for tiny cases and brute-force oracles.
//! - [`sample`]: lazy, reproducible random trees (node-uniform, as the paper; or uniform over
//!   the class).
//! - [`evaluate`]: exact `V_pi(h; s)` and `f_pi(x) = r + gamma V_pi(o_0; c')`.
//! - [`induction`]: the supremum over *all* trees of a signed, weighted objective, by backward
//!   induction, batched over many weight vectors at once.
//! - [`overlay`]: the same supremum when a fixed part of the objective (a true belief) recurs
//!   in many calls: the fixed tree is walked once, each call adds a sparse part.
//!
//! ## References
//! - Spec 02 (`shared/spec/02-rademacher.md`); Kaelbling et al. (1998) for policy trees.

pub mod count;
pub mod enumerate;
pub mod evaluate;
pub mod induction;
pub mod overlay;
pub mod sample;

use crate::model::ActionId;

/// A policy tree, walked with a cursor: [`Policy::first`] enters the depth-1 node of a root
/// observation, [`Policy::child`] follows an observation, [`Policy::action`] reads a node. A
/// cursor makes a lookup O(1) per step, where naming nodes by whole paths would cost O(depth).
/// ```
/// use rademacher::domains::tiger::{Tiger, LISTEN};
/// use rademacher::policy_tree::{enumerate_trees, Policy};
///
/// // Every horizon-1 tree below Listen: an action for each of the two readings.
/// let trees = enumerate_trees(&Tiger::default(), LISTEN, 1, 100).unwrap();
/// assert_eq!(trees.len(), 9);
/// let actions: std::collections::BTreeSet<_> =
///     trees.iter().map(|t| (t.action_at(&[0]), t.action_at(&[1]))).collect();
/// assert_eq!(actions.len(), 9);
/// ```
pub trait Policy<O: Copy> {
    /// A handle on one node.
    type Node<'a>: Copy
    where
        Self: 'a;

    /// The depth-1 node reached by root observation `o0`.
    fn first(&self, o0: O) -> Self::Node<'_>;

    /// The child of `node` reached by observation `o` after the node's own action.
    fn child<'a>(&'a self, node: Self::Node<'a>, o: O) -> Self::Node<'a>;

    /// The action at `node`.
    fn action(&self, node: Self::Node<'_>) -> ActionId;

    /// The action at the node named by its observation history `(o_0, ..., o_{d-1})`, `d >= 1`.
    fn action_at(&self, path: &[O]) -> ActionId {
        let mut node = self.first(path[0]);
        for &o in &path[1..] {
            node = self.child(node, o);
        }
        self.action(node)
    }
}

pub use count::{count_trees, TreeCount};
pub use enumerate::{enumerate_trees, ExplicitTree, TreeNode};
pub use evaluate::Evaluator;
pub use induction::{Induction, RootEntry};
pub use sample::{LazyTree, TreeDistribution, TreeSampler};
