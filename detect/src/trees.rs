//! Decision trees as weldcheck stores them; [`crate::gbdt`] grows them.
//!
//! A tree is stored flat in pre-order: a node is either a split (feature, threshold; the left
//! child is the next node, the right child at `right`) or a leaf (a value). The model file
//! keeps each tree as one hex string of packed little-endian nodes (10 bytes a node), so a
//! model of a few hundred thousand nodes parses in milliseconds.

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
        let mut i = 0usize;
        loop {
            let f = self.feature[i];
            if f == LEAF {
                return self.value[i];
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

    /// Reads packed hex nodes; checks every child index and feature against `features` so a
    /// damaged file cannot make [`Tree::eval`] loop or index out of bounds.
    pub fn from_hex(s: &str, features: usize) -> Result<Tree, String> {
        let bytes = s.as_bytes();
        if !bytes.len().is_multiple_of(20) || bytes.is_empty() {
            return Err(format!("tree of {} hex digits, expected a positive multiple of 20", bytes.len()));
        }
        let nib = |c: u8| -> Result<u8, String> {
            match c {
                b'0'..=b'9' => Ok(c - b'0'),
                b'a'..=b'f' => Ok(c - b'a' + 10),
                _ => Err(format!("{:?} is not a hex digit", c as char)),
            }
        };
        let n = bytes.len() / 20;
        let mut t = Tree { feature: Vec::with_capacity(n), value: Vec::with_capacity(n), right: Vec::with_capacity(n) };
        let mut b = [0u8; 10];
        for node in bytes.chunks_exact(20) {
            for (k, pair) in node.chunks_exact(2).enumerate() {
                b[k] = (nib(pair[0])? << 4) | nib(pair[1])?;
            }
            t.feature.push(u16::from_le_bytes([b[0], b[1]]));
            t.value.push(f32::from_le_bytes([b[2], b[3], b[4], b[5]]));
            t.right.push(u32::from_le_bytes([b[6], b[7], b[8], b[9]]));
        }
        for i in 0..n {
            if t.feature[i] != LEAF {
                let r = t.right[i] as usize;
                if t.feature[i] as usize >= features || i + 1 >= n || r <= i + 1 || r >= n {
                    return Err(format!("node {i} has a bad feature or child index"));
                }
            } else if !t.value[i].is_finite() {
                return Err(format!("leaf {i} holds a non-finite value"));
            }
        }
        Ok(t)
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
        assert!(Tree::from_hex(&hex, 2).is_err());
    }
}
