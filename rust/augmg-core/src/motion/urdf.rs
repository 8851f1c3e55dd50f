//! A minimal URDF reader: the links' collision origins and the joints' kinematic tree.
//!
//! Only what a skeleton needs is read: `<link name>` with the `xyz` of each
//! `<collision><origin>`, and `<joint name type>` with `<parent link>`, `<child link>`,
//! `<origin xyz rpy>` and `<axis xyz>`. Everything else (inertia, geometry, limits,
//! materials) is skipped. The scanner is a small hand-written tokenizer rather than a full
//! XML parser: it accepts CRLF, a UTF-8 BOM, stray NUL bytes after the document (the
//! pybullet `humanoid.urdf` ends with one), comments, processing instructions and spaces
//! around `=`. Errors are `MotionError::Invalid` naming the file and the 1-based line.
// Readers of user files and the walk code: no unwrap, expect or panic (issue 18's audit).
#![cfg_attr(
    not(test),
    deny(clippy::unwrap_used, clippy::expect_used, clippy::panic)
)]

use glam::DVec3;

use crate::motion::MotionError;

/// The kind of a URDF joint.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum JointKind {
    /// No degree of freedom.
    Fixed,
    /// One rotation about `axis`, with limits.
    Revolute,
    /// One rotation about `axis`, unlimited.
    Continuous,
    /// One translation along `axis`.
    Prismatic,
    /// A ball joint (a pybullet extension of URDF).
    Spherical,
    /// Six degrees of freedom.
    Floating,
    /// Two translations in the plane normal to `axis`.
    Planar,
}

impl JointKind {
    fn parse(s: &str) -> Option<JointKind> {
        Some(match s {
            "fixed" => JointKind::Fixed,
            "revolute" => JointKind::Revolute,
            "continuous" => JointKind::Continuous,
            "prismatic" => JointKind::Prismatic,
            "spherical" => JointKind::Spherical,
            "floating" => JointKind::Floating,
            "planar" => JointKind::Planar,
            _ => return None,
        })
    }
}

/// One `<link>`: its name and the `xyz` of its collision origins (link frame).
#[derive(Clone, Debug, PartialEq)]
pub struct UrdfLink {
    /// The link name.
    pub name: String,
    /// `xyz` of each `<collision><origin>`, in file order.
    pub collision_origins: Vec<DVec3>,
}

/// One `<joint>`: the transform from the parent link's frame to the child link's frame.
#[derive(Clone, Debug, PartialEq)]
pub struct UrdfJoint {
    /// The joint name.
    pub name: String,
    /// The joint type.
    pub kind: JointKind,
    /// Name of the parent link.
    pub parent: String,
    /// Name of the child link.
    pub child: String,
    /// `<origin xyz>`: the child frame's position in the parent link's frame.
    pub xyz: DVec3,
    /// `<origin rpy>`: fixed roll, pitch, yaw of the child frame (radians).
    pub rpy: DVec3,
    /// `<axis xyz>` (URDF default 1 0 0).
    pub axis: DVec3,
    /// 1-based line of the `<joint>` tag, for messages.
    pub line: usize,
}

/// The parts of a URDF robot that describe its kinematic tree.
#[derive(Clone, Debug, PartialEq)]
pub struct Urdf {
    /// `<robot name>`.
    pub name: String,
    /// Links in file order.
    pub links: Vec<UrdfLink>,
    /// Joints in file order.
    pub joints: Vec<UrdfJoint>,
}

impl Urdf {
    /// The link with this name.
    pub fn link(&self, name: &str) -> Option<&UrdfLink> {
        self.links.iter().find(|l| l.name == name)
    }

    /// Joints whose parent link is `link`, in file order.
    pub fn child_joints<'a>(&'a self, link: &'a str) -> impl Iterator<Item = &'a UrdfJoint> + 'a {
        self.joints.iter().filter(move |j| j.parent == link)
    }

    /// The one link that is no joint's child (the tree's base).
    pub fn root_link(&self, file: &str) -> Result<&str, MotionError> {
        let roots: Vec<&str> = self
            .links
            .iter()
            .map(|l| l.name.as_str())
            .filter(|n| !self.joints.iter().any(|j| j.child == *n))
            .collect();
        match roots.as_slice() {
            [one] => Ok(one),
            [] => Err(MotionError::Invalid(format!(
                "{file}: the URDF has no root link (every link is some joint's child)"
            ))),
            many => Err(MotionError::Invalid(format!(
                "{file}: the URDF has {} root links ({}); expected one tree",
                many.len(),
                many.join(", ")
            ))),
        }
    }
}

/// Parses URDF text; `file` names the source in error messages.
pub fn parse_urdf(text: &str, file: &str) -> Result<Urdf, MotionError> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let text = text.trim_end_matches(|c: char| c == '\0' || c.is_whitespace());
    let mut scan = Scanner { text, pos: 0, file };
    let mut robot: Option<String> = None;
    let mut links: Vec<UrdfLink> = Vec::new();
    let mut joints: Vec<UrdfJoint> = Vec::new();
    // Open elements: (tag name, line).
    let mut stack: Vec<(String, usize)> = Vec::new();
    while let Some(tag) = scan.next_tag()? {
        if tag.closing {
            match stack.pop() {
                Some((open, _)) if open == tag.name => {}
                Some((open, line)) => {
                    return Err(scan.err(
                        tag.line,
                        format!("</{}> closes <{open}> opened on line {line}", tag.name),
                    ))
                }
                None => return Err(scan.err(tag.line, format!("</{}> closes nothing", tag.name))),
            }
            continue;
        }
        let parent = stack.last().map(|(n, _)| n.as_str());
        let grandparent = stack.len().checked_sub(2).map(|i| stack[i].0.as_str());
        match (tag.name.as_str(), parent) {
            ("robot", None) => robot = Some(tag.attr("name").unwrap_or_default().to_string()),
            ("link", Some("robot")) => links.push(UrdfLink {
                name: tag.required("name", &scan)?.to_string(),
                collision_origins: Vec::new(),
            }),
            ("joint", Some("robot")) => {
                let kind_name = tag.required("type", &scan)?;
                let kind = JointKind::parse(kind_name).ok_or_else(|| {
                    scan.err(tag.line, format!("unknown joint type '{kind_name}'"))
                })?;
                joints.push(UrdfJoint {
                    name: tag.required("name", &scan)?.to_string(),
                    kind,
                    parent: String::new(),
                    child: String::new(),
                    xyz: DVec3::ZERO,
                    rpy: DVec3::ZERO,
                    axis: DVec3::X,
                    line: tag.line,
                });
            }
            ("origin", Some("collision")) if grandparent == Some("link") => {
                let xyz = tag.vec3("xyz", &scan)?.unwrap_or(DVec3::ZERO);
                if let Some(link) = links.last_mut() {
                    link.collision_origins.push(xyz);
                }
            }
            (name @ ("parent" | "child" | "origin" | "axis"), Some("joint"))
                if grandparent == Some("robot") =>
            {
                // The open <joint> under <robot> is the last one pushed.
                if let Some(joint) = joints.last_mut() {
                    match name {
                        "parent" => joint.parent = tag.required("link", &scan)?.to_string(),
                        "child" => joint.child = tag.required("link", &scan)?.to_string(),
                        "origin" => {
                            joint.xyz = tag.vec3("xyz", &scan)?.unwrap_or(DVec3::ZERO);
                            joint.rpy = tag.vec3("rpy", &scan)?.unwrap_or(DVec3::ZERO);
                        }
                        _ => joint.axis = tag.vec3("xyz", &scan)?.unwrap_or(DVec3::X),
                    }
                }
            }
            _ => {}
        }
        if !tag.self_closing {
            stack.push((tag.name.clone(), tag.line));
        }
    }
    if let Some((open, line)) = stack.pop() {
        return Err(scan.err(line, format!("<{open}> is never closed")));
    }
    let name = robot.ok_or_else(|| MotionError::Invalid(format!("{file}: no <robot> element")))?;
    for j in &joints {
        if j.parent.is_empty() || j.child.is_empty() {
            return Err(scan.err(
                j.line,
                format!("joint '{}' lacks a <parent link> or <child link>", j.name),
            ));
        }
        for link in [&j.parent, &j.child] {
            if !links.iter().any(|l| &l.name == link) {
                return Err(scan.err(
                    j.line,
                    format!(
                        "joint '{}' names link '{link}', which is not defined",
                        j.name
                    ),
                ));
            }
        }
        if joints.iter().filter(|k| k.child == j.child).count() > 1 {
            return Err(scan.err(
                j.line,
                format!("link '{}' is the child of more than one joint", j.child),
            ));
        }
    }
    Ok(Urdf {
        name,
        links,
        joints,
    })
}

/// One start, end or empty-element tag.
struct Tag {
    name: String,
    attrs: Vec<(String, String)>,
    closing: bool,
    self_closing: bool,
    line: usize,
}

impl Tag {
    fn attr(&self, key: &str) -> Option<&str> {
        self.attrs
            .iter()
            .find(|(k, _)| k == key)
            .map(|(_, v)| v.as_str())
    }

    fn required(&self, key: &str, scan: &Scanner) -> Result<&str, MotionError> {
        self.attr(key).ok_or_else(|| {
            scan.err(
                self.line,
                format!("<{}> lacks the attribute '{key}'", self.name),
            )
        })
    }

    fn vec3(&self, key: &str, scan: &Scanner) -> Result<Option<DVec3>, MotionError> {
        let Some(value) = self.attr(key) else {
            return Ok(None);
        };
        let nums: Vec<f64> = value
            .split_whitespace()
            .map(|s| s.parse::<f64>())
            .collect::<Result<_, _>>()
            .map_err(|_| {
                scan.err(
                    self.line,
                    format!("<{} {key}=\"{value}\">: not a number list", self.name),
                )
            })?;
        match nums.as_slice() {
            [x, y, z] if nums.iter().all(|v| v.is_finite()) => Ok(Some(DVec3::new(*x, *y, *z))),
            _ => Err(scan.err(
                self.line,
                format!(
                    "<{} {key}=\"{value}\">: expected three finite numbers",
                    self.name
                ),
            )),
        }
    }
}

/// Tag-by-tag cursor over the text.
struct Scanner<'a> {
    text: &'a str,
    pos: usize,
    file: &'a str,
}

impl Scanner<'_> {
    fn line_at(&self, pos: usize) -> usize {
        self.text.as_bytes()[..pos.min(self.text.len())]
            .iter()
            .filter(|&&b| b == b'\n')
            .count()
            + 1
    }

    fn err(&self, line: usize, message: impl std::fmt::Display) -> MotionError {
        MotionError::Invalid(format!("{}:{line}: {message}", self.file))
    }

    /// Skips text, comments, declarations and processing instructions; returns the next tag.
    fn next_tag(&mut self) -> Result<Option<Tag>, MotionError> {
        loop {
            let rest = &self.text[self.pos..];
            let Some(lt) = rest.find('<') else {
                return Ok(None);
            };
            let start = self.pos + lt;
            let body = &self.text[start..];
            let skip_to = |end: &str, what: &str| -> Result<usize, MotionError> {
                body.find(end)
                    .map(|i| start + i + end.len())
                    .ok_or_else(|| self.err(self.line_at(start), format!("unterminated {what}")))
            };
            if body.starts_with("<!--") {
                self.pos = skip_to("-->", "comment")?;
            } else if body.starts_with("<![CDATA[") {
                self.pos = skip_to("]]>", "CDATA section")?;
            } else if body.starts_with("<?") {
                self.pos = skip_to("?>", "processing instruction")?;
            } else if body.starts_with("<!") {
                self.pos = skip_to(">", "declaration")?;
            } else {
                return self.tag(start).map(Some);
            }
        }
    }

    fn tag(&mut self, start: usize) -> Result<Tag, MotionError> {
        let line = self.line_at(start);
        let bytes = self.text.as_bytes();
        let mut i = start + 1;
        let closing = bytes.get(i) == Some(&b'/');
        if closing {
            i += 1;
        }
        let name_start = i;
        while i < bytes.len() && is_name_byte(bytes[i]) {
            i += 1;
        }
        if i == name_start {
            return Err(self.err(line, "'<' not followed by a tag name"));
        }
        let name = self.text[name_start..i].to_string();
        let mut attrs = Vec::new();
        loop {
            while i < bytes.len() && bytes[i].is_ascii_whitespace() {
                i += 1;
            }
            match bytes.get(i) {
                None => return Err(self.err(line, format!("<{name}> is not terminated by '>'"))),
                Some(b'>') => {
                    self.pos = i + 1;
                    return Ok(Tag {
                        name,
                        attrs,
                        closing,
                        self_closing: false,
                        line,
                    });
                }
                Some(b'/') if bytes.get(i + 1) == Some(&b'>') && !closing => {
                    self.pos = i + 2;
                    return Ok(Tag {
                        name,
                        attrs,
                        closing,
                        self_closing: true,
                        line,
                    });
                }
                Some(&b) if is_name_byte(b) && !closing => {
                    let key_start = i;
                    while i < bytes.len() && is_name_byte(bytes[i]) {
                        i += 1;
                    }
                    let key = self.text[key_start..i].to_string();
                    while i < bytes.len() && bytes[i].is_ascii_whitespace() {
                        i += 1;
                    }
                    if bytes.get(i) != Some(&b'=') {
                        return Err(self.err(
                            self.line_at(i),
                            format!("<{name}>: attribute '{key}' has no '=' and value"),
                        ));
                    }
                    i += 1;
                    while i < bytes.len() && bytes[i].is_ascii_whitespace() {
                        i += 1;
                    }
                    let quote = match bytes.get(i) {
                        Some(&q @ (b'"' | b'\'')) => q,
                        _ => {
                            return Err(self.err(
                                self.line_at(i),
                                format!("<{name}>: value of '{key}' is not quoted"),
                            ))
                        }
                    };
                    let value_start = i + 1;
                    let Some(len) = bytes[value_start..].iter().position(|&b| b == quote) else {
                        return Err(self.err(
                            self.line_at(i),
                            format!("<{name}>: value of '{key}' is never closed"),
                        ));
                    };
                    let value = unescape(&self.text[value_start..value_start + len]);
                    attrs.push((key, value));
                    i = value_start + len + 1;
                }
                Some(_) => {
                    return Err(self.err(
                        self.line_at(i),
                        format!("<{name}>: unexpected character in the tag"),
                    ))
                }
            }
        }
    }
}

fn is_name_byte(b: u8) -> bool {
    b.is_ascii_alphanumeric() || matches!(b, b'_' | b'-' | b'.' | b':') || b >= 0x80
}

/// Replaces the five predefined XML entities.
fn unescape(s: &str) -> String {
    if !s.contains('&') {
        return s.to_string();
    }
    s.replace("&lt;", "<")
        .replace("&gt;", ">")
        .replace("&quot;", "\"")
        .replace("&apos;", "'")
        .replace("&amp;", "&")
}

#[cfg(test)]
mod tests {
    use super::*;

    const SMALL: &str = "<?xml version=\"1.0\"?>\r\n<!-- a comment with <tags> -->\r\n\
        <robot name=\"r\">\r\n\
        <link name=\"a\"><collision><origin rpy = \"0 0 0\" xyz = \"0 1 0\" /></collision></link>\r\n\
        <link name='b'/>\r\n\
        <joint name=\"j\" type=\"revolute\">\r\n\
        <parent link=\"a\"/><child link=\"b\"/>\r\n\
        <origin xyz=\"1 2 3\" rpy=\"0 0 0\"/><axis xyz=\"0 0 1\"/>\r\n\
        </joint>\r\n</robot>\r\n\0";

    #[test]
    fn reads_links_joints_and_tolerates_crlf_and_nul() {
        let u = parse_urdf(SMALL, "small.urdf").unwrap();
        assert_eq!(u.name, "r");
        assert_eq!(u.links.len(), 2);
        assert_eq!(u.links[0].collision_origins, vec![DVec3::Y]);
        let j = &u.joints[0];
        assert_eq!(
            (j.name.as_str(), j.kind, j.parent.as_str(), j.child.as_str()),
            ("j", JointKind::Revolute, "a", "b")
        );
        assert_eq!(j.xyz, DVec3::new(1.0, 2.0, 3.0));
        assert_eq!(j.axis, DVec3::Z);
        assert_eq!(j.line, 6);
        assert_eq!(u.root_link("small.urdf").unwrap(), "a");
    }

    #[test]
    fn errors_name_file_and_line() {
        let bad = SMALL.replace("xyz=\"1 2 3\"", "xyz=\"1 2\"");
        let e = parse_urdf(&bad, "small.urdf").unwrap_err().to_string();
        assert!(e.starts_with("small.urdf:8:"), "{e}");
        let unclosed = SMALL.replace("</joint>", "");
        let e = parse_urdf(&unclosed, "small.urdf").unwrap_err().to_string();
        assert!(
            e.contains("small.urdf:10:") && e.contains("</robot>"),
            "{e}"
        );
        let missing = SMALL.replace("<child link=\"b\"/>", "<child link=\"c\"/>");
        let e = parse_urdf(&missing, "small.urdf").unwrap_err().to_string();
        assert!(e.contains("small.urdf:6:") && e.contains("'c'"), "{e}");
    }
}
