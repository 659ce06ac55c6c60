//! Defect classes and sides, with the names of the manifest and the JSON output.

use std::fmt;

/// The defect class of a wheelset's pair of welds.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Class {
    Smooth,
    Convex,
    Concave,
    OneSidedConvex,
    OneSidedConcave,
    Mixed,
}

impl Class {
    pub const ALL: [Class; 6] =
        [Class::Smooth, Class::Convex, Class::Concave, Class::OneSidedConvex, Class::OneSidedConcave, Class::Mixed];

    pub fn as_str(self) -> &'static str {
        match self {
            Class::Smooth => "smooth",
            Class::Convex => "convex",
            Class::Concave => "concave",
            Class::OneSidedConvex => "one-sided-convex",
            Class::OneSidedConcave => "one-sided-concave",
            Class::Mixed => "mixed",
        }
    }

    pub fn parse(s: &str) -> Option<Class> {
        Class::ALL.into_iter().find(|c| c.as_str() == s)
    }
}

impl fmt::Display for Class {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

/// Where the defect is: none, both rails, or one side (for mixed: the convex side).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum DefectSide {
    None,
    Both,
    Left,
    Right,
}

impl DefectSide {
    pub fn as_str(self) -> &'static str {
        match self {
            DefectSide::None => "none",
            DefectSide::Both => "both",
            DefectSide::Left => "left",
            DefectSide::Right => "right",
        }
    }

    pub fn parse(s: &str) -> Option<DefectSide> {
        [DefectSide::None, DefectSide::Both, DefectSide::Left, DefectSide::Right].into_iter().find(|d| d.as_str() == s)
    }

    pub fn mirrored(self) -> DefectSide {
        match self {
            DefectSide::Left => DefectSide::Right,
            DefectSide::Right => DefectSide::Left,
            other => other,
        }
    }
}

impl fmt::Display for DefectSide {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

/// The classifier's target: a class with its side (9 combinations occur).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Label {
    pub class: Class,
    pub side: DefectSide,
}

impl Label {
    /// The nine labels a wheelset can carry, in a fixed order.
    pub fn all() -> Vec<Label> {
        use Class::*;
        use DefectSide as D;
        vec![
            Label { class: Smooth, side: D::None },
            Label { class: Convex, side: D::Both },
            Label { class: Concave, side: D::Both },
            Label { class: OneSidedConvex, side: D::Left },
            Label { class: OneSidedConvex, side: D::Right },
            Label { class: OneSidedConcave, side: D::Left },
            Label { class: OneSidedConcave, side: D::Right },
            Label { class: Mixed, side: D::Left },
            Label { class: Mixed, side: D::Right },
        ]
    }

    /// `class` or `class/side` for one-sided and mixed.
    pub fn name(self) -> String {
        match self.side {
            DefectSide::None | DefectSide::Both => self.class.to_string(),
            s => format!("{}/{}", self.class, s),
        }
    }

    pub fn mirrored(self) -> Label {
        Label { class: self.class, side: self.side.mirrored() }
    }

    /// Index in [`Label::all`].
    pub fn index(self) -> Option<usize> {
        Label::all().iter().position(|l| *l == self)
    }

    /// The label whose weld signs per side are `signs` (+ convex, − concave, 0 smooth).
    pub fn from_signs(signs: [f64; 2]) -> Label {
        use Class::*;
        use DefectSide as D;
        let s = |v: f64| if v > 0.0 { 1 } else if v < 0.0 { -1 } else { 0 };
        let (class, side) = match (s(signs[0]), s(signs[1])) {
            (0, 0) => (Smooth, D::None),
            (1, 1) => (Convex, D::Both),
            (-1, -1) => (Concave, D::Both),
            (1, 0) => (OneSidedConvex, D::Left),
            (0, 1) => (OneSidedConvex, D::Right),
            (-1, 0) => (OneSidedConcave, D::Left),
            (0, -1) => (OneSidedConcave, D::Right),
            (1, -1) => (Mixed, D::Left),
            _ => (Mixed, D::Right),
        };
        Label { class, side }
    }

    /// The label as a record with ABA on the `recorded` rails ([left, right]) shows it: the
    /// weld of a rail without a channel is not seen, so that rail counts as smooth. On a
    /// left-only record a convex pair is the left rail's convex weld, one-sided-convex/left;
    /// a right rail's weld alone is smooth. Unchanged when both or neither rail is recorded.
    pub fn as_recorded(self, recorded: [bool; 2]) -> Label {
        if recorded[0] == recorded[1] {
            return self;
        }
        let signs = self.signs();
        Label::from_signs([0, 1].map(|k| if recorded[k] { signs[k] } else { 0.0 }))
    }

    /// Sign of the weld on each side implied by the label: +1 convex, −1 concave, 0 smooth.
    pub fn signs(self) -> [f64; 2] {
        use Class::*;
        match (self.class, self.side) {
            (Smooth, _) => [0.0, 0.0],
            (Convex, _) => [1.0, 1.0],
            (Concave, _) => [-1.0, -1.0],
            (OneSidedConvex, DefectSide::Right) => [0.0, 1.0],
            (OneSidedConvex, _) => [1.0, 0.0],
            (OneSidedConcave, DefectSide::Right) => [0.0, -1.0],
            (OneSidedConcave, _) => [-1.0, 0.0],
            (Mixed, DefectSide::Right) => [-1.0, 1.0],
            (Mixed, _) => [1.0, -1.0],
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_label_is_its_own_signs() {
        for l in Label::all() {
            assert_eq!(Label::from_signs(l.signs()), l, "{}", l.name());
        }
    }

    /// One channel shows its own rail's weld only; two channels show the label as it is.
    #[test]
    fn a_one_channel_record_shows_its_own_rails_weld() {
        let name = |l: Label, rec: [bool; 2]| l.as_recorded(rec).name();
        let l = |class, side| Label { class, side };
        use Class::*;
        use DefectSide as D;
        assert_eq!(name(l(Convex, D::Both), [true, false]), "one-sided-convex/left");
        assert_eq!(name(l(Concave, D::Both), [false, true]), "one-sided-concave/right");
        assert_eq!(name(l(Mixed, D::Left), [false, true]), "one-sided-concave/right");
        assert_eq!(name(l(Mixed, D::Left), [true, false]), "one-sided-convex/left");
        assert_eq!(name(l(OneSidedConvex, D::Right), [true, false]), "smooth");
        assert_eq!(name(l(OneSidedConcave, D::Left), [true, false]), "one-sided-concave/left");
        for x in Label::all() {
            assert_eq!(x.as_recorded([true, true]), x);
        }
    }
}
