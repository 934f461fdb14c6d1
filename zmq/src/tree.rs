//! The scene hierarchy as CoppeliaSim 4.x clients address it: objects with
//! handles, legacy names (`rollingJoint_fl#0`), aliases (`rollingJoint_fl`)
//! and parents, in scene order.

use std::collections::BTreeMap;

use crate::error::{Error, Result};

/// Longest object name accepted in a tree, bytes (simx's native limit).
pub const MAX_NAME_LEN: usize = simx_protocol::MAX_NAME_LEN;

/// One object, as the server describes it to the hub.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ObjectNode {
    /// Its handle in the native protocol.
    pub handle: i32,
    /// Its legacy (V-REP) name, e.g. `youBot#0`.
    pub name: String,
    /// Its parent's handle; `None` for an object at the scene root.
    pub parent: Option<i32>,
    /// Whether it is a model base (a robot), which `:` paths stop at.
    pub model: bool,
}

impl ObjectNode {
    /// An object at the scene root.
    pub fn root(handle: i32, name: impl Into<String>) -> ObjectNode {
        ObjectNode {
            handle,
            name: name.into(),
            parent: None,
            model: false,
        }
    }

    /// A model base at the scene root (a robot).
    pub fn model(handle: i32, name: impl Into<String>) -> ObjectNode {
        ObjectNode {
            model: true,
            ..ObjectNode::root(handle, name)
        }
    }

    /// An object below `parent`.
    pub fn child(handle: i32, name: impl Into<String>, parent: i32) -> ObjectNode {
        ObjectNode {
            parent: Some(parent),
            ..ObjectNode::root(handle, name)
        }
    }

    /// The unit tests' robot: the model `youBot{suffix}` at handle `root`,
    /// then `parts` below it, each named `{part}{suffix}`, at `root + 1`, `root + 2`, ….
    #[cfg(test)]
    pub(crate) fn youbot(root: i32, suffix: &str, parts: &[&str]) -> Vec<ObjectNode> {
        let mut nodes = vec![ObjectNode::model(root, format!("youBot{suffix}"))];
        for (k, part) in parts.iter().enumerate() {
            nodes.push(ObjectNode::child(
                root + 1 + k as i32,
                format!("{part}{suffix}"),
                root,
            ));
        }
        nodes
    }
}

#[derive(Debug, Clone)]
pub(crate) struct Node {
    pub(crate) handle: i32,
    pub(crate) name: String,
    pub(crate) parent: Option<usize>,
    pub(crate) children: Vec<usize>,
    pub(crate) model: bool,
}

impl Node {
    /// The alias CoppeliaSim gives an object of an older scene: its name up
    /// to the first `#` (coppeliaSimLib, sceneObject.cpp, deserialisation).
    pub(crate) fn alias(&self) -> &str {
        self.name.split('#').next().unwrap_or(&self.name)
    }
}

/// The scene hierarchy. Children and roots keep the order the nodes were given in.
#[derive(Debug, Clone)]
pub struct ObjectTree {
    pub(crate) nodes: Vec<Node>,
    pub(crate) roots: Vec<usize>,
    by_handle: BTreeMap<i32, usize>,
    by_name: BTreeMap<String, usize>,
}

impl ObjectTree {
    /// Build the tree. Handles and names must be unique, names non-empty
    /// and at most [`MAX_NAME_LEN`] bytes, and every parent must come
    /// before its children.
    pub fn new(objects: impl IntoIterator<Item = ObjectNode>) -> Result<ObjectTree> {
        let mut tree = ObjectTree {
            nodes: Vec::new(),
            roots: Vec::new(),
            by_handle: BTreeMap::new(),
            by_name: BTreeMap::new(),
        };
        for o in objects {
            tree.push(o)?;
        }
        Ok(tree)
    }

    fn push(&mut self, o: ObjectNode) -> Result<()> {
        if o.name.is_empty() || o.name.len() > MAX_NAME_LEN {
            return Err(Error::Tree(format!(
                "object {} has a name of {} bytes",
                o.handle,
                o.name.len()
            )));
        }
        let parent = match o.parent {
            None => None,
            Some(p) => Some(*self.by_handle.get(&p).ok_or_else(|| {
                Error::Tree(format!(
                    "{} names parent {p}, which does not come before it",
                    o.name
                ))
            })?),
        };
        let index = self.nodes.len();
        if self.by_handle.insert(o.handle, index).is_some() {
            return Err(Error::Tree(format!("handle {} appears twice", o.handle)));
        }
        if self.by_name.insert(o.name.clone(), index).is_some() {
            return Err(Error::Tree(format!("name {} appears twice", o.name)));
        }
        match parent {
            Some(p) => self.nodes[p].children.push(index),
            None => self.roots.push(index),
        }
        self.nodes.push(Node {
            handle: o.handle,
            name: o.name,
            parent,
            children: Vec::new(),
            model: o.model,
        });
        Ok(())
    }

    pub(crate) fn index_of(&self, handle: i32) -> Option<usize> {
        self.by_handle.get(&handle).copied()
    }

    /// Whether an object has this handle.
    pub fn contains(&self, handle: i32) -> bool {
        self.by_handle.contains_key(&handle)
    }

    /// The handle of the object with this legacy name (`youBot#0`).
    pub fn handle_of_name(&self, name: &str) -> Option<i32> {
        self.by_name.get(name).map(|&i| self.nodes[i].handle)
    }

    /// The parent's handle of `handle`: `Some(None)` at the scene root,
    /// `None` if there is no such object.
    pub fn parent_of(&self, handle: i32) -> Option<Option<i32>> {
        let node = &self.nodes[self.index_of(handle)?];
        Some(node.parent.map(|p| self.nodes[p].handle))
    }

    /// The legacy name of `handle`.
    pub fn name_of(&self, handle: i32) -> Option<&str> {
        Some(&self.nodes[self.index_of(handle)?].name)
    }

    /// The nodes one level below `parent` (the scene roots for `None`).
    pub(crate) fn children(&self, parent: Option<usize>) -> &[usize] {
        match parent {
            Some(p) => &self.nodes[p].children,
            None => &self.roots,
        }
    }

    /// The nearest model base at or above `node`.
    pub(crate) fn model_at_or_above(&self, mut node: Option<usize>) -> Option<usize> {
        while let Some(n) = node {
            if self.nodes[n].model {
                return Some(n);
            }
            node = self.nodes[n].parent;
        }
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn aliases_drop_the_copy_suffix() {
        let t = ObjectTree::new([
            ObjectNode::model(0, "youBot#1"),
            ObjectNode::child(1, "a#b#c", 0),
        ])
        .unwrap();
        assert_eq!(t.nodes[0].alias(), "youBot");
        assert_eq!(t.nodes[1].alias(), "a");
        assert_eq!(t.parent_of(1), Some(Some(0)));
        assert_eq!(t.parent_of(0), Some(None));
        assert_eq!(t.parent_of(7), None);
        assert_eq!(t.handle_of_name("youBot#1"), Some(0));
    }

    #[test]
    fn inconsistent_trees_are_refused() {
        assert!(
            ObjectTree::new([ObjectNode::child(1, "a", 0)]).is_err(),
            "parent after child"
        );
        assert!(ObjectTree::new([ObjectNode::root(0, "a"), ObjectNode::root(0, "b")]).is_err());
        assert!(ObjectTree::new([ObjectNode::root(0, "a"), ObjectNode::root(1, "a")]).is_err());
        assert!(ObjectTree::new([ObjectNode::root(0, "")]).is_err());
        assert!(ObjectTree::new([ObjectNode::root(0, "x".repeat(MAX_NAME_LEN + 1))]).is_err());
    }
}
