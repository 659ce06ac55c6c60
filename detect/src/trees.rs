//! Decision trees as weldcheck stores them; [`crate::gbdt`] grows them.
//!
//! A tree is stored flat in pre-order: a node is either a split (feature, threshold; the left
//! child is the next node, the right child at `right`) or a leaf (a value). The model file
//! keeps each tree as one hex string of packed little-endian nodes (10 bytes a node), so a
//! model of a few hundred thousand nodes parses in milliseconds.

/// What is wrong with a stored tree.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum TreeError {
    #[error("{digits} hex digits: expected a positive multiple of 20 (10 bytes a node)")]
    Length { digits: usize },
    #[error("{0:?} is not a lowercase hex digit")]
    NotHex(char),
    #[error("node {node} splits on feature {feature}: expected a feature below {features}")]
    Feature { node: usize, feature: u16, features: usize },
    #[error("node {node} has its right child at {right}: expected one after its left child and below {nodes}")]
    Child { node: usize, right: u32, nodes: usize },
    #[error("node {node} has threshold {value}: expected a finite number")]
    Threshold { node: usize, value: f32 },
    #[error("leaf {node} holds {value}: expected a finite number")]
    Leaf { node: usize, value: f32 },
}

/// Feature index that marks a leaf.
const LEAF: u16 = u16::MAX;

/// One flat tree.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Tree {
    /// Split feature, or [`LEAF`].
    feature: Vec<u16>,
    /// Split threshold (go left when x ≤ threshold), or the leaf's value.
    value: Vec<f32>,
    /// Index of the right child (splits only).
    right: Vec<u32>,
}

/// A byte's value as a lowercase hex digit, or [`NOT_HEX`].
const NIBBLE: [u8; 256] = {
    let mut t = [NOT_HEX; 256];
    let mut c = 0;
    while c < 16 {
        t[b"0123456789abcdef"[c] as usize] = c as u8;
        c += 1;
    }
    t
};
/// [`NIBBLE`]'s mark of a byte that is no hex digit (a digit's value is below 16).
const NOT_HEX: u8 = 0x80;

impl Tree {
    /// Number of nodes.
    pub fn len(&self) -> usize {
        self.feature.len()
    }

    pub fn is_empty(&self) -> bool {
        self.feature.is_empty()
    }

    /// The leaf value reached by `x` (NaN goes right; callers impute first).
    pub fn eval(&self, x: &[f64]) -> f32 {
        self.value[self.leaf(x)]
    }

    /// The node index of the leaf reached by `x`.
    pub fn leaf(&self, x: &[f64]) -> usize {
        let mut i = 0usize;
        loop {
            let f = self.feature[i];
            if f == LEAF {
                return i;
            }
            let v = x.get(f as usize).copied().unwrap_or(0.0);
            i = if v <= self.value[i] as f64 { i + 1 } else { self.right[i] as usize };
        }
    }

    /// Packed nodes as lowercase hex.
    pub fn to_hex(&self) -> String {
        const HEX: &[u8; 16] = b"0123456789abcdef";
        let mut s = String::with_capacity(self.len() * 20);
        for i in 0..self.len() {
            let mut b = [0u8; 10];
            b[0..2].copy_from_slice(&self.feature[i].to_le_bytes());
            b[2..6].copy_from_slice(&self.value[i].to_le_bytes());
            b[6..10].copy_from_slice(&self.right[i].to_le_bytes());
            for byte in b {
                s.push(HEX[(byte >> 4) as usize] as char);
                s.push(HEX[(byte & 15) as usize] as char);
            }
        }
        s
    }

    /// Reads packed hex nodes (lowercase, as [`Tree::to_hex`] writes them) and checks them
    /// ([`Tree::check`]) so a damaged file cannot make [`Tree::eval`] loop, index out of bounds
    /// or answer NaN.
    pub fn from_hex(s: &str, features: usize) -> Result<Tree, TreeError> {
        let bytes = s.as_bytes();
        if !bytes.len().is_multiple_of(20) || bytes.is_empty() {
            return Err(TreeError::Length { digits: bytes.len() });
        }
        let n = bytes.len() / 20;
        let mut t = Tree { feature: Vec::with_capacity(n), value: Vec::with_capacity(n), right: Vec::with_capacity(n) };
        let mut b = [0u8; 10];
        for node in bytes.chunks_exact(20) {
            // Each digit's value from a table, a digit that is not lowercase hex marked by a high
            // bit, tested once per node.
            let mut bad = 0u8;
            for (k, pair) in node.chunks_exact(2).enumerate() {
                let (hi, lo) = (NIBBLE[pair[0] as usize], NIBBLE[pair[1] as usize]);
                bad |= hi | lo;
                b[k] = (hi << 4) | (lo & 15);
            }
            if bad & NOT_HEX != 0 {
                let c = node.iter().find(|&&c| NIBBLE[c as usize] & NOT_HEX != 0).expect("a digit that is not hex");
                return Err(TreeError::NotHex(*c as char));
            }
            t.feature.push(u16::from_le_bytes([b[0], b[1]]));
            t.value.push(f32::from_le_bytes([b[2], b[3], b[4], b[5]]));
            t.right.push(u32::from_le_bytes([b[6], b[7], b[8], b[9]]));
        }
        t.check(features)?;
        Ok(t)
    }

    /// Checks every node: a split's feature below `features`, its right child after its left
    /// one and inside the tree (so [`Tree::eval`] always moves forward and ends on a leaf),
    /// every threshold and leaf value finite.
    pub fn check(&self, features: usize) -> Result<(), TreeError> {
        let n = self.len();
        if n == 0 {
            return Err(TreeError::Length { digits: 0 });
        }
        for i in 0..n {
            let value = self.value[i];
            if self.feature[i] == LEAF {
                if !value.is_finite() {
                    return Err(TreeError::Leaf { node: i, value });
                }
                continue;
            }
            let (feature, right) = (self.feature[i], self.right[i]);
            if feature as usize >= features {
                return Err(TreeError::Feature { node: i, feature, features });
            }
            if i + 1 >= n || right as usize <= i + 1 || right as usize >= n {
                return Err(TreeError::Child { node: i, right, nodes: n });
            }
            if !value.is_finite() {
                return Err(TreeError::Threshold { node: i, value });
            }
        }
        Ok(())
    }

    /// The largest leaf value's magnitude.
    pub fn max_abs_leaf(&self) -> f32 {
        self.feature.iter().zip(&self.value).filter(|(f, _)| **f == LEAF).fold(0.0, |m, (_, v)| m.max(v.abs()))
    }

    pub(crate) fn push_leaf(&mut self, v: f32) {
        self.feature.push(LEAF);
        self.value.push(v);
        self.right.push(0);
    }

    /// Appends a split (left child next); returns its index for [`Tree::set_right`].
    pub(crate) fn push_split(&mut self, feature: usize, threshold: f32) -> usize {
        self.feature.push(feature as u16);
        self.value.push(threshold);
        self.right.push(0);
        self.feature.len() - 1
    }

    /// Points split `node`'s right child at the next node to be pushed.
    pub(crate) fn set_right(&mut self, node: usize) {
        self.right[node] = self.feature.len() as u32;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn evaluates_and_round_trips_through_hex() {
        // x0 ≤ 1.5 ? (x1 ≤ 0 ? -1 : 2) : 7
        let mut t = Tree::default();
        let root = t.push_split(0, 1.5);
        let inner = t.push_split(1, 0.0);
        t.push_leaf(-1.0);
        t.set_right(inner);
        t.push_leaf(2.0);
        t.set_right(root);
        t.push_leaf(7.0);
        assert_eq!(t.len(), 5);
        assert_eq!(t.eval(&[1.5, 0.0]), -1.0);
        assert_eq!(t.eval(&[1.0, 0.1]), 2.0);
        assert_eq!(t.eval(&[1.6, -5.0]), 7.0);
        let back = Tree::from_hex(&t.to_hex(), 2).unwrap();
        assert_eq!(back, t);
        // A split on feature 1 is refused where rows have one feature; bad text too.
        assert!(Tree::from_hex(&t.to_hex(), 1).is_err());
        assert!(Tree::from_hex("zz", 2).is_err());
        assert!(Tree::from_hex("", 2).is_err());
        // A right child pointing backwards would loop: refused.
        let mut hex = t.to_hex();
        hex.replace_range(12..20, "00000000");
        assert_eq!(Tree::from_hex(&hex, 2), Err(TreeError::Child { node: 0, right: 0, nodes: 5 }));
        assert_eq!(Tree::from_hex("zz", 2), Err(TreeError::Length { digits: 2 }));
        // A digit that is not lowercase hex, in any node and place, is named (the first one).
        let good = t.to_hex();
        for (at, c) in [(0, 'g'), (19, 'G'), (47, 'A'), (99, ' '), (60, '\u{e9}')] {
            let mut bad: Vec<char> = good.chars().collect();
            bad[at] = c;
            let bad: String = bad.into_iter().collect();
            let expected = if c.len_utf8() == 1 { TreeError::NotHex(c) } else { TreeError::Length { digits: bad.len() } };
            assert_eq!(Tree::from_hex(&bad, 2), Err(expected), "{at} {c:?}");
        }
        let mut two = good.clone();
        two.replace_range(41..42, "x");
        two.replace_range(45..46, "y");
        assert_eq!(Tree::from_hex(&two, 2), Err(TreeError::NotHex('x')));
        assert_eq!(t.max_abs_leaf(), 7.0);
    }

    #[test]
    fn non_finite_thresholds_and_leaves_are_refused() {
        // x0 ≤ 1.5 ? -1 : 2, then the threshold and a leaf made NaN / infinite in the hex.
        let mut t = Tree::default();
        let root = t.push_split(0, 1.5);
        t.push_leaf(-1.0);
        t.set_right(root);
        t.push_leaf(2.0);
        let hex = t.to_hex();
        let with = |node: usize, v: f32| {
            let mut h = hex.clone();
            let bytes: String = v.to_le_bytes().iter().map(|b| format!("{b:02x}")).collect();
            h.replace_range(node * 20 + 4..node * 20 + 12, &bytes);
            h
        };
        assert!(Tree::from_hex(&with(0, 1.5), 1).is_ok());
        assert!(matches!(Tree::from_hex(&with(0, f32::NAN), 1), Err(TreeError::Threshold { node: 0, .. })));
        assert!(matches!(Tree::from_hex(&with(2, f32::INFINITY), 1), Err(TreeError::Leaf { node: 2, .. })));
        let msg = Tree::from_hex(&with(1, f32::NAN), 1).unwrap_err().to_string();
        assert_eq!(msg, "leaf 1 holds NaN: expected a finite number");
    }
}
