//! `sim.getObject` paths and `sim.getObjectAlias` names, with CoppeliaSim
//! 4.7's semantics (coppeliaSimLib, sceneObjectContainer.cpp,
//! `getObjectFromPath` and its helpers; manual, accessingSceneObjects.htm):
//!
//! - `/a/b`: `a` anywhere below the scene roots, then `b` anywhere below it;
//!   the levels are searched one after the other, nearest first;
//! - `a[n]`: the n-th object aliased `a` among siblings (0-based);
//! - `a{n}`: the n-th match of the whole path so far, in search order;
//! - `*` and `?` wildcards in aliases;
//! - `./`, `:/`, `.`, `..`, `:`, `::` relative to the `proxy` object
//!   (a remote client has no script object of its own, so without a proxy
//!   `./a` searches from the scene roots and `.` finds nothing).

use crate::tree::ObjectTree;

/// Most tree nodes one lookup may visit: a wildcard path over a deep tree
/// could otherwise take exponential time.
const MAX_VISITS: usize = 200_000;

/// Why a lookup gave up.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PathError {
    /// Longer than the name limit.
    TooLong,
    /// The search visited 200,000 nodes (a wildcard path over a deep tree).
    TooComplex,
}

struct Search<'t> {
    tree: &'t ObjectTree,
    visits: usize,
}

impl ObjectTree {
    /// The handle `path` names, or `None`; `index` skips that many matches
    /// (`-1` or `0`: the first), `proxy` anchors relative paths.
    pub fn resolve(
        &self,
        path: &str,
        index: i64,
        proxy: Option<i32>,
    ) -> Result<Option<i32>, PathError> {
        if path.len() > crate::tree::MAX_NAME_LEN {
            return Err(PathError::TooLong);
        }
        let mut search = Search {
            tree: self,
            visits: 0,
        };
        let mut anchor = proxy.and_then(|h| self.index_of(h));
        let mut rest = path.to_string();
        let mut index = index;
        while !rest.is_empty() {
            let (found, remainder) = search.complex(anchor, &rest, &mut index)?;
            match found {
                Some(node) if remainder.is_empty() => return Ok(Some(self.nodes[node].handle)),
                Some(node) => anchor = Some(node),
                None => return Ok(None),
            }
            rest = remainder;
        }
        Ok(None)
    }
}

impl Search<'_> {
    /// Split off a `…{n}` prefix (searched as the n-th match), or search the whole path.
    fn complex(
        &mut self,
        anchor: Option<usize>,
        path: &str,
        index: &mut i64,
    ) -> Result<(Option<usize>, String), PathError> {
        if let (Some(open), Some(close)) = (path.find('{'), path.find('}')) {
            if close > open + 1 && (close != path.len() - 1 || *index == -1) {
                if let Ok(n) = path[open + 1..close].parse::<i64>() {
                    let mut nth = n;
                    let found = self.simple(anchor, &path[..open], &mut nth)?;
                    let tail = &path[close + 1..];
                    let rest = if tail.is_empty() {
                        String::new()
                    } else {
                        format!(".{tail}")
                    };
                    return Ok((found, rest));
                }
            }
        }
        Ok((self.simple(anchor, path, index)?, String::new()))
    }

    /// An absolute (`/…`) or relative (`.`, `:`) path without `{n}`.
    fn simple(
        &mut self,
        anchor: Option<usize>,
        path: &str,
        index: &mut i64,
    ) -> Result<Option<usize>, PathError> {
        if let Some(rest) = path.strip_prefix('/') {
            if rest.starts_with(['.', ':', '/']) {
                return Ok(None);
            }
            return self.in_tree(None, rest, index);
        }
        if !path.starts_with(['.', ':']) {
            return Ok(None);
        }
        let tree = self.tree;
        match path {
            "." => return Ok(anchor),
            ":" => return Ok(tree.model_at_or_above(anchor)),
            _ => {}
        }
        let mut base = anchor;
        let mut nm = path;
        if let Some(rest) = nm.strip_prefix("./") {
            nm = rest;
        } else if let Some(rest) = nm.strip_prefix(":/") {
            nm = rest;
            base = tree.model_at_or_above(base);
        }
        while nm.starts_with("::") || nm.starts_with("..") {
            let Some(b) = base else { return Ok(None) };
            let model = nm.starts_with("::");
            nm = &nm[2..];
            base = if model {
                let Some(m) = tree.model_at_or_above(Some(b)) else {
                    return Ok(None);
                };
                tree.model_at_or_above(tree.nodes[m].parent)
            } else {
                tree.nodes[b].parent
            };
            if nm.is_empty() {
                return Ok(base);
            }
            match nm.strip_prefix('/') {
                Some(rest) => nm = rest,
                None => return Ok(None),
            }
        }
        self.in_tree(base, nm, index)
    }

    /// Search below `base` (the scene roots for `None`) for `path`'s first
    /// segment, then recursively for the rest; the level below is searched
    /// only after this whole level.
    fn in_tree(
        &mut self,
        base: Option<usize>,
        path: &str,
        index: &mut i64,
    ) -> Result<Option<usize>, PathError> {
        let (segment, rest) = path.split_once('/').unwrap_or((path, ""));
        let (alias, mut nth, by_order) = parse_segment(segment);
        let tree = self.tree;
        let mut next_level = Vec::new();
        for &child in tree.children(base) {
            self.visits += 1;
            if self.visits > MAX_VISITS {
                return Err(PathError::TooComplex);
            }
            let mut explore_below = true;
            if wildcard_match(alias.as_bytes(), tree.nodes[child].alias().as_bytes()) {
                explore_below = !by_order;
                if nth == 0 {
                    if rest.is_empty() {
                        if *index > 0 {
                            *index -= 1;
                        } else {
                            return Ok(Some(child));
                        }
                    } else if let Some(found) = self.in_tree(Some(child), rest, index)? {
                        return Ok(Some(found));
                    }
                }
                if by_order {
                    nth -= 1;
                }
            }
            if explore_below {
                next_level.push(child);
            }
        }
        for child in next_level {
            if let Some(found) = self.in_tree(Some(child), path, index)? {
                return Ok(Some(found));
            }
        }
        Ok(None)
    }
}

/// `alias[n]` → (`alias`, n, true); `alias` → (`alias`, 0, false). A
/// malformed order leaves the text as it is, which then matches nothing.
fn parse_segment(segment: &str) -> (&str, i64, bool) {
    let Some(open) = segment.find('[') else {
        return (segment, 0, false);
    };
    if let Some(inner) = segment[open + 1..].strip_suffix(']') {
        if let Ok(n) = inner.parse::<i64>() {
            return (&segment[..open], n, true);
        }
        return (&segment[..segment.len() - 1], 0, true);
    }
    (segment, 0, true)
}

/// Glob matching: `*` any run of bytes, `?` any one byte. Linear
/// backtracking on the last `*`, so no pattern takes exponential time.
pub(crate) fn wildcard_match(pattern: &[u8], text: &[u8]) -> bool {
    let (mut p, mut t) = (0, 0);
    let mut star: Option<(usize, usize)> = None;
    while t < text.len() {
        if p < pattern.len() && (pattern[p] == b'?' || pattern[p] == text[t]) {
            p += 1;
            t += 1;
        } else if p < pattern.len() && pattern[p] == b'*' {
            star = Some((p, t));
            p += 1;
        } else if let Some((sp, st)) = star {
            p = sp + 1;
            t = st + 1;
            star = Some((sp, st + 1));
        } else {
            return false;
        }
    }
    pattern[p..].iter().all(|&c| c == b'*')
}

impl ObjectTree {
    /// `sim.getObjectAlias(handle, options)` for options −1 (the alias), 0
    /// (with `[n]` when siblings share it), 2 (the full path), 3 and 4
    /// (with `__handle__`); `None` for an unknown handle, `Some(Err(()))`
    /// for the other options, which simx does not compute.
    pub fn alias_of(&self, handle: i32, options: i64) -> Option<Result<String, ()>> {
        let node = self.index_of(handle)?;
        let alias = self.nodes[node].alias().to_string();
        Some(match options {
            -1 => Ok(alias),
            0 => Ok(self.ordered_alias(node)),
            2 => Ok(self.full_path(node)),
            3 if self.resolve(&format!("/{alias}"), 1, None) == Ok(None) => Ok(alias),
            3 | 4 => Ok(format!("{alias}__{handle}__")),
            _ => Err(()),
        })
    }

    /// The alias, with `[n]` if a sibling has the same alias
    /// (sceneObjectContainer.cpp, `_handleOrderIndexOfOrphans`, and its per-parent twin).
    fn ordered_alias(&self, node: usize) -> String {
        let alias = self.nodes[node].alias();
        let siblings = self.children(self.nodes[node].parent);
        let same: Vec<usize> = siblings
            .iter()
            .copied()
            .filter(|&s| self.nodes[s].alias() == alias)
            .collect();
        if same.len() < 2 {
            return alias.to_string();
        }
        let order = same.iter().position(|&s| s == node).unwrap_or(0);
        format!("{alias}[{order}]")
    }

    fn full_path(&self, node: usize) -> String {
        let own = format!("/{}", self.ordered_alias(node));
        match self.nodes[node].parent {
            Some(p) => self.full_path(p) + &own,
            None => own,
        }
    }
}

#[cfg(test)]
#[path = "path_tests.rs"]
mod tests;
