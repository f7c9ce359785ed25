//! Model interchange: `touchdown export` (OpenSim `.osim`, MuJoCo MJCF,
//! URDF) and `touchdown import` (a planar OpenSim model into a spec).
//!
//! The body frame of every segment has its origin at the segment's
//! proximal joint and the segment along its y axis (+y for an `up`, −y for a
//! `down` segment), so at φ = 0 every frame is aligned with the ground; the
//! centre of mass, the contacts and the children's joints lie on that axis.
//!
//! OpenSim (4.x): the root hangs on the ground by a `PlanarJoint`
//! (coordinates: the root's rotation about +z, then the base point x, y),
//! every other segment on its parent by a `PinJoint` about +z. OpenSim's
//! coordinates are counter-clockwise: the rotation is κ·φ (κ = −1 for up,
//! +1 for down segments) and a pin's angle κ_child·ψ, named like the spec's
//! angle with the suffix `_ccw` where κ = −1 (see [`crate::id::osim_angle_name`];
//! `touchdown id` reads both forms). Contacts are markers `contact_NAME`
//! (reaction) and `load_NAME` (load), each segment's distal end a marker
//! `SEG_distal`; OpenSim's Ixx, Iyy are set to the sagittal inertia Izz and
//! Izz/10 (only Izz acts in the plane). The names OpenSim has no place for
//! (joint moments, reactions, the angle limits on φ) are kept in a comment
//! `touchdown-spec …` that `import` reads back; without it import names
//! the moments `JOINT_moment`, the reactions `NAME_fx`, `NAME_fy`, `NAME_m`.
//!
//! MJCF and URDF use the x–z plane (x forward, z up; the spec's y is their
//! z); each hinge's axis is (0, −κ, 0), so its angle is the spec's φ (root)
//! or ψ (joints) and keeps the spec's name; the base point is two slide
//! (prismatic) joints. URDF's root chain: `world` → `X` (prismatic x) →
//! `Y` (prismatic z) → the root (continuous); contacts are massless links
//! on fixed joints; MJCF's contacts are sites.

use crate::id::{kappa, osim_angle_name};
use crate::models::Model;
use std::fmt::Write as _;
use std::path::Path;

/// The marker line of an exported `.osim`, MJCF or URDF file.
pub const XML_MARKER: &str =
    "<!-- touchdown: written by touchdown export, replaced by its next run -->";
/// The marker line of an imported spec.
pub const TOML_MARKER: &str = "# touchdown: written by touchdown import, replaced by its next run";

/// An export format.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Format {
    /// OpenSim 4 model.
    Osim,
    /// MuJoCo MJCF.
    Mjcf,
    /// URDF.
    Urdf,
}

impl Format {
    /// The marker line `--out` looks for.
    pub fn marker(self) -> &'static str {
        XML_MARKER
    }
}

/// Why an OpenSim file cannot be imported.
#[derive(Debug, thiserror::Error)]
pub enum InterchangeError {
    #[error(transparent)]
    Read(#[from] crate::motion::TableError),
    #[error("{file}:{line}:{col}: not XML: {reason}")]
    Xml {
        file: String,
        line: u32,
        col: u32,
        reason: String,
    },
    #[error("{file}:{line}: cannot represent: {what}")]
    Unsupported {
        file: String,
        line: u32,
        what: String,
    },
    #[error("{file}:{line}: <{element}>: `{text}` is not {expected}")]
    Value {
        file: String,
        line: u32,
        element: String,
        text: String,
        expected: &'static str,
    },
    #[error("{file}: {what}")]
    Structure { file: String, what: String },
}

/// A number in the shortest form that reads back to the same `f64`.
fn num(v: f64) -> String {
    let v = if v == 0.0 { 0.0 } else { v };
    format!("{v}")
}

fn vec3(v: [f64; 3]) -> String {
    format!("{} {} {}", num(v[0]), num(v[1]), num(v[2]))
}

/// The names of each contact's three components, if every contact has
/// three (true of every spec whose loads number three per contact).
fn contact_components(m: &Model) -> Option<Vec<[&'static str; 3]>> {
    (m.loads.len() == 3 * m.contacts.len())
        .then(|| m.loads.chunks(3).map(|c| [c[0], c[1], c[2]]).collect())
}

fn joint_index(m: &Model, seg: usize) -> usize {
    m.joint_segments.iter().position(|&s| s == seg).unwrap_or(0)
}

/// The `touchdown-spec` comment: names OpenSim has no place for.
fn spec_comment(m: &Model) -> String {
    let mut s = String::from("<!-- touchdown-spec");
    for (j, &seg) in m.joint_segments.iter().enumerate() {
        let _ = write!(s, "\n  moment {} {}", m.segments[seg], m.joint_moments[j]);
    }
    for k in 0..m.segments.len() {
        let _ = write!(s, "\n  angle {} {}", m.segments[k], m.coordinates[k]);
        if m.angle_min[k].is_finite() && m.angle_max[k].is_finite() {
            let _ = write!(
                s,
                "\n  limits {} {} {}",
                m.segments[k],
                num(m.angle_min[k]),
                num(m.angle_max[k])
            );
        }
    }
    if let Some(cc) = contact_components(m) {
        for (c, names) in cc.iter().enumerate() {
            if !m.contact_is_load[c] {
                let _ = write!(
                    s,
                    "\n  reaction {} {} {} {}",
                    m.contacts[c], names[0], names[1], names[2]
                );
            }
        }
    }
    s.push_str("\n-->");
    s
}

/// A point on segment `seg` at distance `at` along it, in its body frame
/// (spec plane: x, y).
fn on_axis(m: &Model, seg: usize, at: f64) -> [f64; 2] {
    [0.0, m.direction[seg] * at]
}

/// The model as text in `format`.
pub fn export(m: &Model, format: Format) -> String {
    match format {
        Format::Osim => export_osim(m),
        Format::Mjcf => export_mjcf(m),
        Format::Urdf => export_urdf(m),
    }
}

fn root_of(m: &Model) -> usize {
    (0..m.segments.len())
        .find(|&s| m.parent[s].is_none())
        .unwrap_or(0)
}

fn export_osim(m: &Model) -> String {
    let nseg = m.segments.len();
    let root = root_of(m);
    let mut s = String::new();
    s.push_str("<?xml version=\"1.0\" encoding=\"UTF-8\" ?>\n");
    s.push_str(XML_MARKER);
    s.push('\n');
    s.push_str("<OpenSimDocument Version=\"40000\">\n");
    let _ = writeln!(s, "  <Model name=\"{}\">", m.name);
    let _ = writeln!(s, "    {}", spec_comment(m).replace('\n', "\n    "));
    let _ = writeln!(
        s,
        "    <credits>touchdown export of {} (planar: the x-y plane, rotations about +z)</credits>",
        m.spec
    );
    let _ = writeln!(s, "    <gravity>0 {} 0</gravity>", num(-m.gravity));
    s.push_str("    <length_units>meters</length_units>\n    <force_units>N</force_units>\n");
    s.push_str("    <Ground name=\"ground\" />\n");
    s.push_str("    <BodySet name=\"bodyset\">\n      <objects>\n");
    for k in 0..nseg {
        let c = on_axis(m, k, m.com[k]);
        let i = m.inertia[k];
        let _ = writeln!(s, "        <Body name=\"{}\">", m.segments[k]);
        let _ = writeln!(s, "          <mass>{}</mass>", num(m.mass[k]));
        let _ = writeln!(
            s,
            "          <mass_center>{}</mass_center>",
            vec3([c[0], c[1], 0.0])
        );
        let _ = writeln!(
            s,
            "          <inertia>{} {} {} 0 0 0</inertia>",
            num(i),
            num(i / 10.0),
            num(i)
        );
        s.push_str("        </Body>\n");
    }
    s.push_str("      </objects>\n    </BodySet>\n");
    s.push_str("    <JointSet name=\"jointset\">\n      <objects>\n");
    let frame = |s: &mut String, name: &str, parent: &str, t: [f64; 2]| {
        let _ = writeln!(s, "            <PhysicalOffsetFrame name=\"{name}\">");
        let _ = writeln!(s, "              <socket_parent>{parent}</socket_parent>");
        let _ = writeln!(
            s,
            "              <translation>{}</translation>",
            vec3([t[0], t[1], 0.0])
        );
        s.push_str("              <orientation>0 0 0</orientation>\n");
        s.push_str("            </PhysicalOffsetFrame>\n");
    };
    let coord = |s: &mut String, name: &str, rotational: bool| {
        let _ = writeln!(s, "            <Coordinate name=\"{name}\">");
        s.push_str("              <default_value>0</default_value>\n");
        if rotational {
            s.push_str("              <range>-6.2831853071795862 6.2831853071795862</range>\n");
        } else {
            s.push_str("              <range>-1000 1000</range>\n");
        }
        s.push_str("            </Coordinate>\n");
    };
    for k in 0..nseg {
        let seg = m.segments[k];
        if k == root {
            s.push_str("        <PlanarJoint name=\"base\">\n");
            s.push_str("          <socket_parent_frame>ground_offset</socket_parent_frame>\n");
            let _ = writeln!(
                s,
                "          <socket_child_frame>{seg}_offset</socket_child_frame>"
            );
            s.push_str("          <coordinates>\n");
            coord(&mut s, &osim_angle_name(m, k), true);
            coord(&mut s, m.coordinates[nseg], false);
            coord(&mut s, m.coordinates[nseg + 1], false);
            s.push_str("          </coordinates>\n          <frames>\n");
            frame(&mut s, "ground_offset", "/ground", [0.0, 0.0]);
            frame(
                &mut s,
                &format!("{seg}_offset"),
                &format!("/bodyset/{seg}"),
                [0.0, 0.0],
            );
            s.push_str("          </frames>\n        </PlanarJoint>\n");
        } else {
            let p = m.parent[k].unwrap_or(root);
            let pname = m.segments[p];
            let _ = writeln!(s, "        <PinJoint name=\"{}\">", m.joints[k]);
            let _ = writeln!(
                s,
                "          <socket_parent_frame>{pname}_offset_{seg}</socket_parent_frame>"
            );
            let _ = writeln!(
                s,
                "          <socket_child_frame>{seg}_offset</socket_child_frame>"
            );
            s.push_str("          <coordinates>\n");
            coord(&mut s, &osim_angle_name(m, k), true);
            s.push_str("          </coordinates>\n          <frames>\n");
            frame(
                &mut s,
                &format!("{pname}_offset_{seg}"),
                &format!("/bodyset/{pname}"),
                on_axis(m, p, m.attach[k]),
            );
            frame(
                &mut s,
                &format!("{seg}_offset"),
                &format!("/bodyset/{seg}"),
                [0.0, 0.0],
            );
            s.push_str("          </frames>\n        </PinJoint>\n");
        }
    }
    s.push_str("      </objects>\n    </JointSet>\n");
    s.push_str("    <MarkerSet name=\"markerset\">\n      <objects>\n");
    let marker = |s: &mut String, name: &str, seg: usize, at: f64| {
        let p = on_axis(m, seg, at);
        let _ = writeln!(s, "        <Marker name=\"{name}\">");
        let _ = writeln!(
            s,
            "          <socket_parent_frame>/bodyset/{}</socket_parent_frame>",
            m.segments[seg]
        );
        let _ = writeln!(
            s,
            "          <location>{}</location>",
            vec3([p[0], p[1], 0.0])
        );
        s.push_str("          <fixed>true</fixed>\n        </Marker>\n");
    };
    for k in 0..nseg {
        marker(&mut s, &format!("{}_distal", m.segments[k]), k, m.length[k]);
    }
    for c in 0..m.contacts.len() {
        let kind = if m.contact_is_load[c] {
            "load"
        } else {
            "contact"
        };
        marker(
            &mut s,
            &format!("{kind}_{}", m.contacts[c]),
            m.contact_segments[c],
            m.contact_points_at[c],
        );
    }
    s.push_str("      </objects>\n    </MarkerSet>\n  </Model>\n</OpenSimDocument>\n");
    s
}

/// The spec's (x, y) in the x–z plane of MJCF and URDF.
fn xz(p: [f64; 2]) -> String {
    vec3([p[0], 0.0, p[1]])
}

fn hinge_axis(m: &Model, seg: usize) -> String {
    vec3([0.0, -kappa(m, seg), 0.0])
}

fn angle_name(m: &Model, seg: usize) -> &'static str {
    match m.parent[seg] {
        None => m.coordinates[seg],
        Some(_) => m.joint_angles[joint_index(m, seg)],
    }
}

fn export_mjcf(m: &Model) -> String {
    let nseg = m.segments.len();
    let root = root_of(m);
    let mut s = String::new();
    let _ = writeln!(s, "<mujoco model=\"{}\">", m.name);
    let _ = writeln!(s, "  {XML_MARKER}");
    let _ = writeln!(
        s,
        "  <!-- touchdown export of {}: the spec's x-y plane is MuJoCo's x-z plane -->",
        m.spec
    );
    s.push_str("  <compiler angle=\"radian\" />\n");
    let _ = writeln!(s, "  <option gravity=\"0 0 {}\" />", num(-m.gravity));
    s.push_str("  <worldbody>\n");
    fn body(m: &Model, s: &mut String, k: usize, depth: usize, pos: [f64; 2], nseg: usize) {
        let pad = "  ".repeat(depth + 2);
        let _ = writeln!(
            s,
            "{pad}<body name=\"{}\" pos=\"{}\">",
            m.segments[k],
            xz(pos)
        );
        if m.parent[k].is_none() {
            let _ = writeln!(
                s,
                "{pad}  <joint name=\"{}\" type=\"slide\" axis=\"1 0 0\" />",
                m.coordinates[nseg]
            );
            let _ = writeln!(
                s,
                "{pad}  <joint name=\"{}\" type=\"slide\" axis=\"0 0 1\" />",
                m.coordinates[nseg + 1]
            );
        }
        let _ = writeln!(
            s,
            "{pad}  <joint name=\"{}\" type=\"hinge\" axis=\"{}\" />",
            angle_name(m, k),
            hinge_axis(m, k)
        );
        let i = m.inertia[k];
        let _ = writeln!(
            s,
            "{pad}  <inertial pos=\"{}\" mass=\"{}\" diaginertia=\"{} {} {}\" />",
            xz(on_axis(m, k, m.com[k])),
            num(m.mass[k]),
            num(i),
            num(i),
            num(i / 10.0)
        );
        let _ = writeln!(
            s,
            "{pad}  <site name=\"{}_distal\" pos=\"{}\" />",
            m.segments[k],
            xz(on_axis(m, k, m.length[k]))
        );
        for c in 0..m.contacts.len() {
            if m.contact_segments[c] == k {
                let kind = if m.contact_is_load[c] {
                    "load"
                } else {
                    "contact"
                };
                let _ = writeln!(
                    s,
                    "{pad}  <site name=\"{kind}_{}\" pos=\"{}\" />",
                    m.contacts[c],
                    xz(on_axis(m, k, m.contact_points_at[c]))
                );
            }
        }
        for c in 0..nseg {
            if m.parent[c] == Some(k) {
                body(m, s, c, depth + 1, on_axis(m, k, m.attach[c]), nseg);
            }
        }
        let _ = writeln!(s, "{pad}</body>");
    }
    body(m, &mut s, root, 0, [0.0, 0.0], nseg);
    s.push_str("  </worldbody>\n</mujoco>\n");
    s
}

fn export_urdf(m: &Model) -> String {
    let nseg = m.segments.len();
    let mut s = String::new();
    s.push_str("<?xml version=\"1.0\" ?>\n");
    s.push_str(XML_MARKER);
    s.push('\n');
    let _ = writeln!(s, "<robot name=\"{}\">", m.name);
    let _ = writeln!(s, "  <!-- touchdown export of {}: the spec's x-y plane is URDF's x-z plane; gravity {} m/s^2 along -z -->", m.spec, num(m.gravity));
    s.push_str("  <link name=\"world\" />\n");
    let (bx, by) = (m.coordinates[nseg], m.coordinates[nseg + 1]);
    let _ = writeln!(
        s,
        "  <link name=\"{bx}_link\" />\n  <link name=\"{by}_link\" />"
    );
    let _ = writeln!(s, "  <joint name=\"{bx}\" type=\"prismatic\">\n    <parent link=\"world\" />\n    <child link=\"{bx}_link\" />\n    <axis xyz=\"1 0 0\" />\n    <limit lower=\"-1000\" upper=\"1000\" effort=\"1e9\" velocity=\"1e3\" />\n  </joint>");
    let _ = writeln!(s, "  <joint name=\"{by}\" type=\"prismatic\">\n    <parent link=\"{bx}_link\" />\n    <child link=\"{by}_link\" />\n    <axis xyz=\"0 0 1\" />\n    <limit lower=\"-1000\" upper=\"1000\" effort=\"1e9\" velocity=\"1e3\" />\n  </joint>");
    for k in 0..nseg {
        let i = m.inertia[k];
        let _ = writeln!(s, "  <link name=\"{}\">", m.segments[k]);
        let _ = writeln!(
            s,
            "    <inertial>\n      <origin xyz=\"{}\" rpy=\"0 0 0\" />\n      <mass value=\"{}\" />\n      <inertia ixx=\"{}\" iyy=\"{}\" izz=\"{}\" ixy=\"0\" ixz=\"0\" iyz=\"0\" />\n    </inertial>",
            xz(on_axis(m, k, m.com[k])),
            num(m.mass[k]),
            num(i),
            num(i),
            num(i / 10.0)
        );
        s.push_str("  </link>\n");
        let (parent, origin) = match m.parent[k] {
            None => (format!("{by}_link"), [0.0, 0.0]),
            Some(p) => (m.segments[p].to_string(), on_axis(m, p, m.attach[k])),
        };
        let _ = writeln!(
            s,
            "  <joint name=\"{}\" type=\"continuous\">\n    <parent link=\"{parent}\" />\n    <child link=\"{}\" />\n    <origin xyz=\"{}\" rpy=\"0 0 0\" />\n    <axis xyz=\"{}\" />\n  </joint>",
            angle_name(m, k),
            m.segments[k],
            xz(origin),
            hinge_axis(m, k)
        );
    }
    let frame = |s: &mut String, name: &str, seg: usize, at: f64| {
        let _ = writeln!(
            s,
            "  <link name=\"{name}\" />\n  <joint name=\"{name}_fixed\" type=\"fixed\">\n    <parent link=\"{}\" />\n    <child link=\"{name}\" />\n    <origin xyz=\"{}\" rpy=\"0 0 0\" />\n  </joint>",
            m.segments[seg],
            xz(on_axis(m, seg, at))
        );
    };
    for k in 0..nseg {
        frame(&mut s, &format!("{}_distal", m.segments[k]), k, m.length[k]);
    }
    for c in 0..m.contacts.len() {
        let kind = if m.contact_is_load[c] {
            "load"
        } else {
            "contact"
        };
        frame(
            &mut s,
            &format!("{kind}_{}", m.contacts[c]),
            m.contact_segments[c],
            m.contact_points_at[c],
        );
    }
    s.push_str("</robot>\n");
    s
}

// ---------------------------------------------------------------- import

struct Ctx<'a> {
    file: &'a str,
    doc: &'a roxmltree::Document<'a>,
}

impl Ctx<'_> {
    fn line(&self, n: roxmltree::Node) -> u32 {
        self.doc.text_pos_at(n.range().start).row
    }
    fn unsupported(&self, n: roxmltree::Node, what: impl Into<String>) -> InterchangeError {
        InterchangeError::Unsupported {
            file: self.file.into(),
            line: self.line(n),
            what: what.into(),
        }
    }
    fn structure(&self, what: impl Into<String>) -> InterchangeError {
        InterchangeError::Structure {
            file: self.file.into(),
            what: what.into(),
        }
    }
    fn child<'b>(&self, n: roxmltree::Node<'b, 'b>, tag: &str) -> Option<roxmltree::Node<'b, 'b>> {
        n.children().find(|c| c.has_tag_name(tag))
    }
    fn text<'b>(
        &self,
        n: roxmltree::Node<'b, 'b>,
        tag: &str,
    ) -> Option<(roxmltree::Node<'b, 'b>, String)> {
        self.child(n, tag)
            .map(|c| (c, c.text().unwrap_or("").trim().to_string()))
    }
    fn numbers(
        &self,
        n: roxmltree::Node,
        tag: &str,
        count: usize,
    ) -> Result<Option<Vec<f64>>, InterchangeError> {
        let Some((c, t)) = self.text(n, tag) else {
            return Ok(None);
        };
        let v: Option<Vec<f64>> = t
            .split_whitespace()
            .map(|x| x.parse::<f64>().ok().filter(|v| v.is_finite()))
            .collect();
        match v {
            Some(v) if v.len() == count => Ok(Some(v)),
            _ => Err(InterchangeError::Value {
                file: self.file.into(),
                line: self.line(c),
                element: tag.into(),
                text: t,
                expected: match count {
                    1 => "a finite number",
                    3 => "three finite numbers",
                    _ => "six finite numbers",
                },
            }),
        }
    }
}

struct Body {
    name: String,
    mass: f64,
    com: [f64; 3],
    izz: f64,
}

struct Joint {
    name: String,
    parent: Option<usize>,
    child: usize,
    /// Translation of the parent offset frame in the parent body.
    at: [f64; 3],
    /// Rotation coordinate name; for the root also the x, y names.
    coords: Vec<String>,
}

fn tidy_label(n: &str) -> String {
    n.trim_start_matches("/bodyset/")
        .trim_start_matches("../")
        .trim_start_matches("bodyset/")
        .to_string()
}

/// Reads an `.osim` file and returns the spec's TOML text.
pub fn import_file(path: &Path) -> Result<String, InterchangeError> {
    let text = crate::motion::read_text(path)?;
    import_osim(&path.display().to_string(), &text)
}

/// Reads the text of a planar OpenSim model into the TOML of a spec.
pub fn import_osim(file: &str, text: &str) -> Result<String, InterchangeError> {
    let opts = roxmltree::ParsingOptions {
        allow_dtd: false,
        ..Default::default()
    };
    let doc = roxmltree::Document::parse_with_options(text, opts).map_err(|e| {
        let p = e.pos();
        InterchangeError::Xml {
            file: file.into(),
            line: p.row,
            col: p.col,
            reason: e.to_string(),
        }
    })?;
    let cx = Ctx { file, doc: &doc };
    let root_el = doc.root_element();
    let model = if root_el.has_tag_name("Model") {
        root_el
    } else {
        cx.child(root_el, "Model").ok_or_else(|| {
            cx.structure(
                "no <Model> element (an OpenSim 4 .osim file has <OpenSimDocument><Model>)",
            )
        })?
    };
    let name = model.attribute("name").unwrap_or("imported").to_string();
    let gravity = cx
        .numbers(model, "gravity", 3)?
        .unwrap_or(vec![0.0, -9.80665, 0.0]);
    if gravity[0] != 0.0 || gravity[2] != 0.0 || gravity[1] > 0.0 {
        let n = cx.child(model, "gravity").unwrap_or(model);
        return Err(cx.unsupported(
            n,
            format!(
                "gravity {:?} m/s^2: only gravity along -y is planar",
                gravity
            ),
        ));
    }
    // Names OpenSim has no place for.
    let mut moments = std::collections::BTreeMap::new();
    let mut angles = std::collections::BTreeMap::new();
    let mut limits = std::collections::BTreeMap::new();
    let mut reactions = std::collections::BTreeMap::new();
    for c in model.children().filter(|c| c.is_comment()) {
        let t = c.text().unwrap_or("");
        let Some(body) = t.trim_start().strip_prefix("touchdown-spec") else {
            continue;
        };
        for l in body.lines() {
            let w: Vec<&str> = l.split_whitespace().collect();
            match w.as_slice() {
                ["moment", seg, m] => {
                    moments.insert(seg.to_string(), m.to_string());
                }
                ["angle", seg, a] => {
                    angles.insert(seg.to_string(), a.to_string());
                }
                ["limits", seg, lo, hi] => {
                    if let (Ok(lo), Ok(hi)) = (lo.parse::<f64>(), hi.parse::<f64>()) {
                        limits.insert(seg.to_string(), (lo, hi));
                    }
                }
                ["reaction", c, x, y, mm] => {
                    reactions.insert(
                        c.to_string(),
                        [x.to_string(), y.to_string(), mm.to_string()],
                    );
                }
                _ => {}
            }
        }
    }
    for set in ["ConstraintSet", "ControllerSet"] {
        if let Some(s) = cx.child(model, set) {
            let n = cx
                .child(s, "objects")
                .map_or(0, |o| o.children().filter(|c| c.is_element()).count());
            if n > 0 {
                return Err(cx.unsupported(s, format!("<{set}> holds {n} element(s); constraints and controllers change the dynamics and have no place in a spec")));
            }
        }
    }
    // Bodies.
    let bodyset = cx
        .child(model, "BodySet")
        .and_then(|b| cx.child(b, "objects"))
        .ok_or_else(|| cx.structure("no <BodySet><objects>"))?;
    let mut bodies = Vec::new();
    for b in bodyset.children().filter(|c| c.is_element()) {
        if !b.has_tag_name("Body") {
            return Err(cx.unsupported(b, format!("<{}> in the BodySet", b.tag_name().name())));
        }
        let bname = b.attribute("name").unwrap_or("").to_string();
        let mass = cx.numbers(b, "mass", 1)?.map(|v| v[0]).unwrap_or(0.0);
        let com = cx.numbers(b, "mass_center", 3)?.unwrap_or(vec![0.0; 3]);
        let inertia = cx.numbers(b, "inertia", 6)?.unwrap_or(vec![0.0; 6]);
        if mass.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater) {
            return Err(cx.unsupported(
                b,
                format!("body {bname}: mass {mass} kg (a spec segment needs a positive mass)"),
            ));
        }
        if com[2] != 0.0 {
            return Err(cx.unsupported(
                b,
                format!(
                    "body {bname}: centre of mass off the x-y plane (z = {} m)",
                    com[2]
                ),
            ));
        }
        bodies.push(Body {
            name: bname,
            mass,
            com: [com[0], com[1], com[2]],
            izz: inertia[2],
        });
    }
    let body_index = |label: &str| bodies.iter().position(|b| b.name == tidy_label(label));
    // Joints.
    let jointset = cx
        .child(model, "JointSet")
        .and_then(|b| cx.child(b, "objects"))
        .ok_or_else(|| cx.structure("no <JointSet><objects>"))?;
    let mut joints: Vec<Joint> = Vec::new();
    for j in jointset.children().filter(|c| c.is_element()) {
        let kind = j.tag_name().name();
        let jname = j.attribute("name").unwrap_or("").to_string();
        let coords: Vec<roxmltree::Node> = cx
            .child(j, "coordinates")
            .map(|c| {
                c.children()
                    .filter(|c| c.has_tag_name("Coordinate"))
                    .collect()
            })
            .unwrap_or_default();
        let coord_names: Vec<String> = coords
            .iter()
            .map(|c| c.attribute("name").unwrap_or("").to_string())
            .collect();
        let locked = |c: &roxmltree::Node| {
            cx.text(*c, "locked").is_some_and(|(_, t)| t == "true")
                && cx
                    .text(*c, "default_value")
                    .is_none_or(|(_, t)| t.parse::<f64>().is_ok_and(|v| v == 0.0))
        };
        let used: Vec<String> = match kind {
            "PinJoint" => coord_names.clone(),
            "PlanarJoint" => coord_names.clone(),
            "FreeJoint" => {
                // rx, ry, rz, tx, ty, tz: planar if rx, ry, tz are locked at 0.
                if coords.len() != 6 || ![0usize, 1, 5].iter().all(|&i| locked(&coords[i])) {
                    return Err(cx.unsupported(j, format!("FreeJoint {jname}: only a free joint whose rx, ry and tz coordinates are locked at 0 is planar")));
                }
                vec![coord_names[2].clone(), coord_names[3].clone(), coord_names[4].clone()]
            }
            other => {
                return Err(cx.unsupported(j, format!("joint {jname} is a {other}; a spec has a planar (or sagittal free) joint at the root and pin joints")))
            }
        };
        let want = if kind == "PinJoint" { 1 } else { 3 };
        if used.len() != want {
            return Err(cx.unsupported(
                j,
                format!(
                    "{kind} {jname} has {} coordinate(s), expected {want}",
                    used.len()
                ),
            ));
        }
        // Offset frames.
        let mut frames = std::collections::BTreeMap::new();
        if let Some(fs) = cx.child(j, "frames") {
            for f in fs
                .children()
                .filter(|c| c.has_tag_name("PhysicalOffsetFrame"))
            {
                let fname = f.attribute("name").unwrap_or("").to_string();
                let parent = cx
                    .text(f, "socket_parent")
                    .map(|(_, t)| t)
                    .unwrap_or_default();
                let t = cx.numbers(f, "translation", 3)?.unwrap_or(vec![0.0; 3]);
                let o = cx.numbers(f, "orientation", 3)?.unwrap_or(vec![0.0; 3]);
                if o.iter().any(|&v| v != 0.0) {
                    return Err(cx.unsupported(f, format!("joint {jname}: frame {fname} is rotated ({} {} {} rad); a spec's joint frames are aligned with the bodies", o[0], o[1], o[2])));
                }
                frames.insert(fname, (parent, [t[0], t[1], t[2]]));
            }
        }
        let socket = |tag: &str| -> Result<(Option<usize>, [f64; 3]), InterchangeError> {
            let (n, label) = cx
                .text(j, tag)
                .ok_or_else(|| cx.unsupported(j, format!("joint {jname}: no <{tag}> (OpenSim 3 files are not read; open and save the model in OpenSim 4)")))?;
            let (target, t) = match frames.get(&label) {
                Some((p, t)) => (p.clone(), *t),
                None => (label.clone(), [0.0; 3]),
            };
            let target = tidy_label(&target);
            if target == "ground" || target == "/ground" {
                return Ok((None, t));
            }
            let b = body_index(&target).ok_or_else(|| cx.unsupported(n, format!("joint {jname}: frame `{label}` is on `{target}`, which is neither ground nor a body")))?;
            Ok((Some(b), t))
        };
        let (parent, at) = socket("socket_parent_frame")?;
        let (child, ct) = socket("socket_child_frame")?;
        let Some(child) = child else {
            return Err(cx.unsupported(j, format!("joint {jname}: its child is the ground")));
        };
        if ct != [0.0; 3] {
            return Err(cx.unsupported(j, format!("joint {jname}: the child frame is offset ({} {} {} m) from body {}'s origin; a spec's body origin is its proximal joint", ct[0], ct[1], ct[2], bodies[child].name)));
        }
        if at[2] != 0.0 {
            return Err(cx.unsupported(
                j,
                format!("joint {jname}: off the x-y plane (z = {} m)", at[2]),
            ));
        }
        match (kind, parent) {
            ("PinJoint", None) => return Err(cx.unsupported(j, format!("joint {jname}: a pin joint to the ground (a spec's root has a floating base point: a planar joint)"))),
            ("PlanarJoint" | "FreeJoint", Some(_)) => return Err(cx.unsupported(j, format!("joint {jname}: a {kind} between two bodies"))),
            ("PlanarJoint" | "FreeJoint", None) if at != [0.0; 3] => return Err(cx.unsupported(j, format!("joint {jname}: the ground frame is offset from the origin"))),
            _ => {}
        }
        joints.push(Joint {
            name: jname,
            parent,
            child,
            at,
            coords: used,
        });
    }
    let roots: Vec<&Joint> = joints.iter().filter(|j| j.parent.is_none()).collect();
    if roots.len() != 1 {
        return Err(cx.structure(format!(
            "{} joints to the ground; a spec has exactly one (the root's planar joint)",
            roots.len()
        )));
    }
    for (b, body) in bodies.iter().enumerate() {
        let n = joints.iter().filter(|j| j.child == b).count();
        if n != 1 {
            return Err(cx.structure(format!(
                "body {} is the child of {n} joints; a spec's segment hangs on exactly one",
                body.name
            )));
        }
    }
    // Markers.
    let mut markers: Vec<(String, usize, [f64; 3])> = Vec::new();
    if let Some(ms) = cx
        .child(model, "MarkerSet")
        .and_then(|b| cx.child(b, "objects"))
    {
        for mk in ms.children().filter(|c| c.has_tag_name("Marker")) {
            let mname = mk.attribute("name").unwrap_or("").to_string();
            let parent = cx
                .text(mk, "socket_parent_frame")
                .map(|(_, t)| t)
                .unwrap_or_default();
            let loc = cx.numbers(mk, "location", 3)?.unwrap_or(vec![0.0; 3]);
            if let Some(b) = body_index(&parent) {
                markers.push((mname, b, [loc[0], loc[1], loc[2]]));
            }
        }
    }
    // Segments in parents-first order (BodySet order where it allows).
    let mut order: Vec<usize> = Vec::new();
    let mut placed = vec![false; bodies.len()];
    while order.len() < bodies.len() {
        let before = order.len();
        for (b, done) in placed.clone().iter().enumerate() {
            if *done {
                continue;
            }
            let j = joints
                .iter()
                .find(|j| j.child == b)
                .expect("checked: one joint per body");
            if j.parent.is_none_or(|p| placed[p]) {
                placed[b] = true;
                order.push(b);
            }
        }
        if order.len() == before {
            return Err(cx.structure("the joints form a loop"));
        }
    }
    // Direction, length and the points on each body's axis.
    let tol = 1e-12;
    let mut sigma = vec![0.0; bodies.len()];
    let mut length = vec![0.0; bodies.len()];
    for (b, body) in bodies.iter().enumerate() {
        let mut pts: Vec<(String, [f64; 3])> =
            vec![(format!("the centre of mass of {}", body.name), body.com)];
        for j in joints.iter().filter(|j| j.parent == Some(b)) {
            pts.push((format!("joint {}", j.name), j.at));
        }
        for (mn, mb, loc) in &markers {
            if *mb == b
                && (mn.starts_with("contact_")
                    || mn.starts_with("load_")
                    || *mn == format!("{}_distal", body.name))
            {
                pts.push((format!("marker {mn}"), *loc));
            }
        }
        for (what, p) in &pts {
            if p[0].abs() > tol || p[2].abs() > tol {
                let line = cx.line(model);
                return Err(InterchangeError::Unsupported {
                    file: file.into(),
                    line,
                    what: format!("{what} is at ({} {} {}) m in body {}, off the body's y axis; a spec's segment is a rod along its axis", p[0], p[1], p[2], body.name),
                });
            }
        }
        let distal = markers
            .iter()
            .find(|(mn, mb, _)| *mb == b && *mn == format!("{}_distal", body.name));
        let (s, l) = match distal {
            Some((_, _, loc)) => (loc[1].signum(), loc[1].abs()),
            None => {
                let far = pts.iter().map(|(_, p)| p[1]).fold(0.0f64, |a, y| {
                    if y.abs() > a.abs() {
                        y
                    } else {
                        a
                    }
                });
                (far.signum(), far.abs())
            }
        };
        if l.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater) {
            return Err(cx.structure(format!("body {}: no point along its y axis gives it a length (add a marker {}_distal at its distal end)", body.name, body.name)));
        }
        for (what, p) in &pts {
            if p[1] * s < -tol || p[1].abs() > l * (1.0 + 1e-12) {
                return Err(cx.structure(format!(
                    "body {}: {what} at y = {} m lies outside the segment from 0 to {} m",
                    body.name,
                    p[1],
                    s * l
                )));
            }
        }
        sigma[b] = s;
        length[b] = l;
    }
    // The TOML.
    let root_joint = roots[0];
    let base = root_joint.name.clone();
    let mut t = String::new();
    let _ = writeln!(t, "{TOML_MARKER}");
    let _ = writeln!(t, "# imported from {file}: a planar OpenSim model; check the names, then `cargo build` derives it.");
    t.push_str("\n[model]\n");
    let _ = writeln!(t, "name = {}", toml_str(&name));
    let _ = writeln!(
        t,
        "source = {}",
        toml_str(&format!("touchdown import of {file}"))
    );
    let _ = writeln!(t, "gravity = \"{} m/s^2\"", num(-gravity[1]));
    t.push_str("\n[base]\n");
    let _ = writeln!(t, "name = {}", toml_str(&base));
    let _ = writeln!(t, "x = {}", toml_str(&root_joint.coords[1]));
    let _ = writeln!(t, "y = {}", toml_str(&root_joint.coords[2]));
    let strip = |n: &str, s: f64| -> String {
        match n.strip_suffix("_ccw") {
            Some(stem) if s > 0.0 => stem.to_string(),
            _ => n.to_string(),
        }
    };
    for &b in &order {
        let body = &bodies[b];
        let j = joints
            .iter()
            .find(|j| j.child == b)
            .expect("one joint per body");
        let s = sigma[b];
        t.push_str("\n[[segment]]\n");
        let _ = writeln!(t, "name = {}", toml_str(&body.name));
        let parent_name = match j.parent {
            None => base.clone(),
            Some(p) => bodies[p].name.clone(),
        };
        let _ = writeln!(t, "parent = {}", toml_str(&parent_name));
        if let Some(p) = j.parent {
            let _ = writeln!(t, "attach = \"{} m\"", num(j.at[1] * sigma[p]));
        }
        let _ = writeln!(t, "direction = \"{}\"", if s > 0.0 { "up" } else { "down" });
        let osim_angle = strip(&j.coords[0], s);
        let phi = match (j.parent, angles.get(&body.name)) {
            (_, Some(a)) => a.clone(),
            (None, None) => osim_angle.clone(),
            (Some(_), None) => format!("phi_{}", body.name),
        };
        let _ = writeln!(t, "angle = {}", toml_str(&phi));
        let _ = writeln!(t, "length = \"{} m\"", num(length[b]));
        let _ = writeln!(t, "mass = \"{} kg\"", num(body.mass));
        let _ = writeln!(t, "com = \"{} m\"", num(body.com[1] * s));
        let _ = writeln!(t, "inertia = \"{} kg*m^2\"", num(body.izz));
        if let Some((lo, hi)) = limits.get(&body.name) {
            let _ = writeln!(
                t,
                "limits = {{ min = \"{} rad\", max = \"{} rad\" }}",
                num(*lo),
                num(*hi)
            );
        }
        if j.parent.is_some() {
            let moment = moments
                .get(&body.name)
                .cloned()
                .unwrap_or_else(|| format!("{}_moment", j.name));
            let _ = writeln!(
                t,
                "joint = {{ name = {}, moment = {}, angle = {} }}",
                toml_str(&j.name),
                toml_str(&moment),
                toml_str(&osim_angle)
            );
        }
        if s > 0.0 && !j.coords[0].ends_with("_ccw") {
            let _ = writeln!(t, "# OpenSim's coordinate {} is counter-clockwise, this segment's angle clockwise: rename it {}_ccw in a motion for `touchdown id`", j.coords[0], j.coords[0]);
        }
    }
    for &b in &order {
        for (mn, mb, loc) in &markers {
            if *mb != b {
                continue;
            }
            let (load, cname) = if let Some(c) = mn.strip_prefix("contact_") {
                (false, c)
            } else if let Some(c) = mn.strip_prefix("load_") {
                (true, c)
            } else {
                continue;
            };
            t.push_str("\n[[contact]]\n");
            if load || cname != bodies[b].name {
                let _ = writeln!(t, "name = {}", toml_str(cname));
            }
            let _ = writeln!(t, "segment = {}", toml_str(&bodies[b].name));
            let _ = writeln!(t, "at = \"{} m\"", num(loc[1] * sigma[b]));
            if load {
                t.push_str("load = true\n");
            } else {
                let r = reactions.get(cname).cloned().unwrap_or_else(|| {
                    [
                        format!("{cname}_fx"),
                        format!("{cname}_fy"),
                        format!("{cname}_m"),
                    ]
                });
                let _ = writeln!(
                    t,
                    "force_x = {}\nforce_y = {}\nmoment = {}",
                    toml_str(&r[0]),
                    toml_str(&r[1]),
                    toml_str(&r[2])
                );
            }
        }
    }
    Ok(t)
}

/// A TOML basic string.
fn toml_str(s: &str) -> String {
    let mut o = String::from("\"");
    for ch in s.chars() {
        match ch {
            '"' => o.push_str("\\\""),
            '\\' => o.push_str("\\\\"),
            c if c.is_control() => {
                let _ = write!(o, "\\u{:04x}", c as u32);
            }
            c => o.push(c),
        }
    }
    o.push('"');
    o
}
