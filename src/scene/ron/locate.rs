//! Where an item of a RON scene stands in its text, for error messages.
//!
//! serde hands the validator values without positions, so a semantic error
//! (an unknown material, a NaN radius) is placed by reading the text again:
//! a small scanner that knows RON's brackets, strings and comments walks to
//! the item (a top-level section, a material by its map key, the i-th light,
//! object or track by list position) and then to the field inside it. It
//! never fails a load: an item it cannot find just gives no line.

/// An item of the scene file.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Locus<'a> {
    /// A top-level field's value (`"render"`, `"camera"`, `"animation"`),
    /// or `"Scene"` for the scene itself (`background`, `ambient_light`).
    Section(&'a str),
    /// The entry of the `materials` map with this key.
    Material(&'a str),
    /// The `index`-th entry of the `objects` list (its name, if any, is for
    /// messages only: names need not be unique).
    Object { index: usize, name: Option<&'a str> },
    /// The i-th entry of the `lights` list, whatever its kind.
    Light(usize),
    /// The i-th entry of `animation`'s `tracks` list.
    Track(usize),
}

impl Locus<'_> {
    /// How a message names the item: `object "ball"`, `light 2`.
    pub fn item_name(self) -> String {
        match self {
            Locus::Section(s) => s.to_string(),
            Locus::Material(m) => format!("material \"{m}\""),
            Locus::Object { name: Some(n), .. } => format!("object \"{n}\""),
            Locus::Object { index, name: None } => format!("object {index} (unnamed)"),
            Locus::Light(i) => format!("light {i}"),
            Locus::Track(i) => format!("animation track {i}"),
        }
    }
}

use super::scan::{Scanner, is_ident};

/// A half-open byte range of the text.
type Span = (usize, usize);

/// Finds items and fields in one scene's text.
pub struct Locator<'a> {
    text: &'a str,
}

impl<'a> Locator<'a> {
    pub fn new(text: &'a str) -> Self {
        Self { text }
    }

    /// 1-based line of `field` (dotted for nesting: `transform.scale`)
    /// inside the item, or of the item itself when the field is not written
    /// out; `None` when the item cannot be found.
    pub fn line(&self, locus: Locus, field: &str) -> Option<usize> {
        let item = self.item(locus)?;
        let mut at = item;
        for key in field.split('.') {
            match self.key_value(at, key) {
                Some(v) => at = v,
                None => break,
            }
        }
        Some(self.line_of(at.0))
    }

    fn line_of(&self, pos: usize) -> usize {
        self.text[..pos].matches('\n').count() + 1
    }

    /// The span of an item's value.
    fn item(&self, locus: Locus) -> Option<Span> {
        let scene = self.scene()?;
        match locus {
            Locus::Section("Scene") => Some(scene),
            Locus::Section(s) => self.key_value(scene, s),
            Locus::Material(name) => {
                let map = self.key_value(scene, "materials")?;
                self.elements(map).into_iter().find_map(|entry| {
                    let (key, value) = self.map_entry(entry)?;
                    (key == name).then_some(value)
                })
            }
            Locus::Object { index, .. } => self.element(scene, &["objects"], index),
            Locus::Light(i) => self.element(scene, &["lights"], i),
            Locus::Track(i) => self.element(scene, &["animation", "tracks"], i),
        }
    }

    /// The `index`-th element of the list at the key path `keys`.
    fn element(&self, scene: Span, keys: &[&str], index: usize) -> Option<Span> {
        let mut at = scene;
        for key in keys {
            at = self.key_value(at, key)?;
        }
        self.elements(at).get(index).copied()
    }

    /// The whole scene value: from the first bracket to the end.
    fn scene(&self) -> Option<Span> {
        let mut scan = Scanner::new(self.text, 0);
        while let Some((i, b)) = scan.next_code() {
            // Skip a leading `#![enable(...)]` attribute.
            if b == b'#' {
                let close = self.text[i..].find(']')?;
                scan.pos = i + close + 1;
                continue;
            }
            if b == b'(' {
                return Some((i, self.value_end(i)));
            }
        }
        None
    }

    /// The value of `key:` among the direct fields of the bracketed value
    /// `span`, or failing that at any depth inside it.
    fn key_value(&self, span: Span, key: &str) -> Option<Span> {
        let open = self.open_bracket(span)?;
        let at = self
            .find_key(open, span.1, key, true)
            .or_else(|| self.find_key(open, span.1, key, false))?;
        let start = self.skip_space(at);
        Some((start, self.value_end(start)))
    }

    /// Position just after `key:` (the key a whole identifier), searching
    /// after the bracket at `open`; `direct` keeps to depth 1.
    fn find_key(&self, open: usize, end: usize, key: &str, direct: bool) -> Option<usize> {
        let bytes = self.text.as_bytes();
        let mut scan = Scanner::new(self.text, open);
        let mut depth = 0usize;
        while let Some((i, b)) = scan.next_code() {
            if i >= end {
                break;
            }
            match b {
                b'(' | b'[' | b'{' => depth += 1,
                b')' | b']' | b'}' => depth = depth.saturating_sub(1),
                _ if (!direct || depth == 1)
                    && self.text[i..].starts_with(key)
                    && (i == 0 || !is_ident(bytes[i - 1])) =>
                {
                    let after = i + key.len();
                    let colon = self.skip_space(after);
                    if bytes.get(after).is_none_or(|&c| !is_ident(c))
                        && bytes.get(colon) == Some(&b':')
                    {
                        return Some(colon + 1);
                    }
                }
                _ => {}
            }
        }
        None
    }

    /// The first bracket of a value (`(`, `[` or `{`, after an optional
    /// variant name such as `Directional`).
    fn open_bracket(&self, span: Span) -> Option<usize> {
        let mut scan = Scanner::new(self.text, span.0);
        while let Some((i, b)) = scan.next_code() {
            if i >= span.1 {
                return None;
            }
            match b {
                b'(' | b'[' | b'{' => return Some(i),
                b if is_ident(b) => {}
                _ => return None,
            }
        }
        None
    }

    /// Where the value starting at `start` ends: the `,` or closing bracket
    /// that ends it, at its own depth.
    fn value_end(&self, start: usize) -> usize {
        let mut scan = Scanner::new(self.text, start);
        let mut depth = 0usize;
        while let Some((i, b)) = scan.next_code() {
            match b {
                b'(' | b'[' | b'{' => depth += 1,
                b')' | b']' | b'}' => {
                    if depth <= 1 {
                        return if depth == 0 { i } else { i + 1 };
                    }
                    depth -= 1;
                }
                b',' if depth == 0 => return i,
                _ => {}
            }
        }
        self.text.len()
    }

    /// The comma-separated elements of a bracketed value.
    fn elements(&self, span: Span) -> Vec<Span> {
        let Some(open) = self.open_bracket(span) else {
            return Vec::new();
        };
        let mut out = Vec::new();
        let mut start = open + 1;
        loop {
            let s = self.skip_space(start);
            if s >= span.1 || matches!(self.text.as_bytes()[s], b')' | b']' | b'}') {
                break;
            }
            let e = self.value_end(s);
            out.push((s, e));
            if e >= span.1 || self.text.as_bytes()[e] != b',' {
                break;
            }
            start = e + 1;
        }
        out
    }

    /// `"key": value` of a map entry.
    fn map_entry(&self, entry: Span) -> Option<(&'a str, Span)> {
        let text = &self.text[entry.0..entry.1];
        let rest = text.strip_prefix('"')?;
        let close = rest.find('"')?;
        let key = &rest[..close];
        let colon = entry.0 + 1 + close + 1;
        let colon = self.skip_space(colon);
        (self.text.as_bytes().get(colon) == Some(&b':'))
            .then(|| (key, (self.skip_space(colon + 1), entry.1)))
    }

    /// The first position at or after `pos` that is not space or a comment.
    fn skip_space(&self, pos: usize) -> usize {
        let mut scan = Scanner::new(self.text, pos);
        scan.next_code().map_or(self.text.len(), |(i, _)| i)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const SCENE: &str = r#"// A "lights:" mention in a comment, and a Spot, must not count.
Scene(
    camera: (position: (0.0, 1.0, -5.0), look_at: (0.0, 0.0, 0.0)),
    render: (
        width: 64,
        height: 48,
    ),
    background: (0.1, 0.1, 0.1),
    materials: {
        "red": (albedo: (0.8, 0.1, 0.1)),
        "glass": (
            transmit: (1.0, 1.0, 1.0),
            ior: 1.5,
        ),
        "checker": (albedo: Checker(size: 1.0,
            a: (1.0, 1.0, 1.0), b: (0.0, 0.0, 0.0))),
    },
    lights: [
        Point(position: (0.0, 4.0, 0.0), intensity: (10.0, 10.0, 10.0)),
        Directional(
            direction: (0.0, -1.0, 0.0),
            irradiance: (1.0, 1.0, 1.0),
        ),
        Spot(position: (1.0, 4.0, 0.0), direction: (0.0, -1.0, 0.0),
            intensity: (5.0, 5.0, 5.0), outer_angle_deg: 30.0),
    ],
    objects: [
        (name: "ball", shape: Sphere(radius: 1.0), material: "red"),
        (shape: Quad(half_size: (5.0, 5.0)), material: "glass",
            transform: (translation: (0.0, -1.0, 0.0),
                scale: (1.0, 1.0, 1.0))),
        (name: "ball", shape: Sphere(radius: 0.5), material: "glass"),
    ],
    animation: (
        tracks: [
            (target: Object("ball"), property: Translation, keys: [(0.0, (0.0, 0.0, 0.0))]),
            (target: Camera, property: Vfov,
                keys: [(0.0, 40.0)]),
        ],
    ),
)
"#;

    fn line(locus: Locus, field: &str) -> Option<usize> {
        Locator::new(SCENE).line(locus, field)
    }

    #[test]
    fn sections_and_the_scene_itself() {
        assert_eq!(line(Locus::Section("render"), "height"), Some(6));
        assert_eq!(line(Locus::Section("camera"), "look_at"), Some(3));
        // A field not written out gives the section's own line.
        assert_eq!(line(Locus::Section("render"), "max_depth"), Some(4));
        // Fields of the scene itself, such as the background.
        assert_eq!(line(Locus::Section("Scene"), "background"), Some(8));
        assert_eq!(line(Locus::Section("animation"), "fps"), Some(34));
    }

    #[test]
    fn materials_by_their_map_key_not_by_any_mention() {
        // "red" and "glass" are also written as objects' materials (and
        // "glass" as a string elsewhere): the map entry is what counts.
        assert_eq!(line(Locus::Material("glass"), "ior"), Some(13));
        assert_eq!(line(Locus::Material("red"), "albedo"), Some(10));
        assert_eq!(line(Locus::Material("checker"), "albedo.b"), Some(16));
        assert_eq!(line(Locus::Material("checker"), "albedo.size"), Some(15));
        assert_eq!(line(Locus::Material("missing"), "ior"), None);
    }

    #[test]
    fn lights_by_position_whatever_their_kinds() {
        assert_eq!(line(Locus::Light(0), "intensity"), Some(19));
        assert_eq!(line(Locus::Light(1), "irradiance"), Some(22));
        assert_eq!(line(Locus::Light(1), "color"), Some(20));
        assert_eq!(line(Locus::Light(2), "outer_angle_deg"), Some(25));
        assert_eq!(line(Locus::Light(3), "position"), None);
    }

    #[test]
    fn objects_by_index_even_when_a_name_appears_twice() {
        let ball = |index| Locus::Object {
            index,
            name: Some("ball"),
        };
        assert_eq!(line(ball(0), "radius"), Some(28));
        assert_eq!(line(ball(2), "material"), Some(32));
        let unnamed = Locus::Object {
            index: 1,
            name: None,
        };
        assert_eq!(line(unnamed, "transform.scale"), Some(31));
        assert_eq!(line(unnamed, "transform.translation"), Some(30));
        assert_eq!(line(unnamed, "half_size"), Some(29));
    }

    #[test]
    fn tracks_by_position() {
        assert_eq!(line(Locus::Track(0), "target"), Some(36));
        assert_eq!(line(Locus::Track(1), "target"), Some(37));
        assert_eq!(line(Locus::Track(1), "keys"), Some(38));
        assert_eq!(line(Locus::Track(2), "keys"), None);
    }

    #[test]
    fn item_names() {
        assert_eq!(Locus::Light(2).item_name(), "light 2");
        assert_eq!(
            Locus::Object {
                index: 1,
                name: None
            }
            .item_name(),
            "object 1 (unnamed)"
        );
        assert_eq!(Locus::Material("glass").item_name(), "material \"glass\"");
    }
}
