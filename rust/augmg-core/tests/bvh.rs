//! BVH reading, writing, FK and resampling against independent references.

mod common;

use augmg_core::motion::{bvh_string, parse_bvh, read_bvh, Channel, Motion, MotionError};
use glam::{DMat3, DMat4, DQuat, DVec3};
use proptest::prelude::*;

/// Independent FK straight from the BVH text: 4x4 matrices built channel by channel.
fn reference_world_positions(text: &str) -> Vec<Vec<DVec3>> {
    let mut parents: Vec<Option<usize>> = Vec::new();
    let mut offsets = Vec::new();
    let mut channels: Vec<Vec<String>> = Vec::new();
    let mut stack: Vec<usize> = Vec::new();
    let mut lines = text.lines();
    let mut in_end = 0;
    for line in lines.by_ref() {
        let w: Vec<&str> = line.split_whitespace().collect();
        match w.first().copied() {
            Some("ROOT") | Some("JOINT") => {
                parents.push(stack.last().copied());
                offsets.push(DVec3::ZERO);
                channels.push(Vec::new());
                stack.push(parents.len() - 1);
            }
            Some("End") => in_end = 1,
            Some("OFFSET") if in_end == 0 => {
                let v: Vec<f64> = w[1..4].iter().map(|s| s.parse().unwrap()).collect();
                *offsets.last_mut().unwrap() = DVec3::new(v[0], v[1], v[2]);
            }
            Some("CHANNELS") => {
                *channels.last_mut().unwrap() = w[2..].iter().map(|s| s.to_string()).collect()
            }
            Some("}") => {
                if in_end > 0 {
                    in_end = 0;
                } else {
                    stack.pop();
                }
            }
            Some("MOTION") => break,
            _ => {}
        }
    }
    // An OFFSET always follows its joint's opening brace, before any child joint.
    let mut out = Vec::new();
    for line in lines.skip(2) {
        let vals: Vec<f64> = line
            .split_whitespace()
            .map(|s| s.parse().unwrap())
            .collect();
        if vals.is_empty() {
            continue;
        }
        let mut k = 0;
        let mut world: Vec<DMat4> = Vec::new();
        for j in 0..parents.len() {
            let mut local = DMat4::from_translation(offsets[j]);
            for c in &channels[j] {
                let v = vals[k];
                k += 1;
                local *= match c.as_str() {
                    "Xposition" => DMat4::from_translation(DVec3::X * v),
                    "Yposition" => DMat4::from_translation(DVec3::Y * v),
                    "Zposition" => DMat4::from_translation(DVec3::Z * v),
                    "Xrotation" => DMat4::from_rotation_x(v.to_radians()),
                    "Yrotation" => DMat4::from_rotation_y(v.to_radians()),
                    "Zrotation" => DMat4::from_rotation_z(v.to_radians()),
                    other => panic!("{other}"),
                };
            }
            let m = match parents[j] {
                Some(p) => world[p] * local,
                None => local,
            };
            world.push(m);
        }
        out.push(world.iter().map(|m| m.w_axis.truncate()).collect());
    }
    out
}

/// Largest world-position difference, joint by joint in the same order.
fn max_world_error(a: &Motion, b: &Motion) -> f64 {
    a.world_positions()
        .iter()
        .zip(b.world_positions())
        .map(|(p, q)| (*p - q).length())
        .fold(0.0, f64::max)
}

#[test]
fn every_shared_file_loads_and_matches_matrix_fk() {
    let files = common::bvh_files(&common::data_dir().join("mocap"));
    assert!(
        files.len() >= 30,
        "expected the shared mocap set, found {}",
        files.len()
    );
    for path in files {
        let motion = read_bvh(&path).unwrap_or_else(|e| panic!("{e}"));
        let text = std::fs::read_to_string(&path).unwrap();
        let reference = reference_world_positions(&text);
        assert_eq!(reference.len(), motion.frame_count(), "{}", path.display());
        let height = motion.skeleton().rest_extent(1);
        let world = motion.world_positions();
        let n = motion.joint_count();
        // The whole-clip transforms and any run of frames give the same positions.
        assert_eq!(motion.world_transforms().1, world, "{}", path.display());
        let (s, e) = (motion.frame_count() / 3, motion.frame_count() / 3 + 1);
        assert_eq!(motion.world_positions_of(s..e), world[s * n..e * n]);
        for (f, frame) in reference.iter().enumerate() {
            for (j, p) in frame.iter().enumerate() {
                let err = (world[f * n + j] - *p).length();
                assert!(
                    err <= 1e-9 * height.max(1.0),
                    "{} frame {f} joint {j}: {err}",
                    path.display()
                );
            }
        }
    }
}

#[test]
fn bvh_round_trip_keeps_every_shared_motion() {
    for path in common::bvh_files(&common::data_dir().join("mocap")) {
        let a = read_bvh(&path).unwrap();
        let b = parse_bvh(bvh_string(&a).as_bytes(), "round-trip").unwrap();
        let c = parse_bvh(bvh_string(&b).as_bytes(), "round-trip-2").unwrap();
        assert_eq!(a.skeleton(), b.skeleton(), "{}", path.display());
        assert!((a.fps() - b.fps()).abs() < 1e-6 * a.fps());
        let height = a.skeleton().rest_extent(1);
        for m in [&b, &c] {
            let err = max_world_error(&a, m);
            assert!(
                err <= 1e-5 * height,
                "{}: world error {err} (height {height})",
                path.display()
            );
            for (q, r) in a.rotations().iter().zip(m.rotations()) {
                assert!(q.dot(*r).abs() > 1.0 - 1e-10, "{}", path.display());
            }
        }
    }
}

#[test]
fn boxing_header_count_mismatch_only_warns() {
    let m = read_bvh(&common::data_dir().join("mocap/assimp/Boxing_Toes.bvh")).unwrap();
    assert_eq!(m.frame_count(), 3070);
    assert_eq!(m.warnings.len(), 1);
    assert!(m.warnings[0].contains("3069") && m.warnings[0].contains("3070"));
}

#[test]
fn iclone_hip_root_uses_offset_plus_channel() {
    let m = read_bvh(&common::data_dir().join("mocap/cmu_iclone/002_05.bvh")).unwrap();
    let root = &m.skeleton().joints()[0];
    assert_eq!(root.name, "CC_Base_Hip");
    assert!((root.offset.y - 105.214226).abs() < 1e-9);
    // Hips about a metre up, not at the channel's ~5 cm.
    let y = m.world_positions()[0].y;
    assert!(y > 90.0 && y < 120.0, "hip height {y}");
}

const SMALL: &str = "HIERARCHY\nROOT Hips\n{\n\tOFFSET 0 0 0\n\tCHANNELS 6 Xposition Yposition Zposition Zrotation Yrotation Xrotation\n\tJOINT Left Leg\n\t{\n\t\tOFFSET 1 -2 0\n\t\tCHANNELS 3 Zrotation Xrotation Yrotation\n\t\tEnd Site\n\t\t{\n\t\t\tOFFSET 0 -3 0\n\t\t}\n\t}\n}\nMOTION\nFrames: 2\nFrame Time: 0.04\n0 1 2 10 20 30 5 6 7\n1 1 2 11 21 31 6 7 8\n";

fn bvh_error(text: &[u8]) -> (usize, String) {
    match parse_bvh(text, "case.bvh") {
        Err(MotionError::Bvh {
            file,
            line,
            message,
        }) => {
            assert_eq!(file, "case.bvh");
            (line, message)
        }
        Err(e) => panic!("wrong error kind: {e}"),
        Ok(_) => panic!("accepted bad input"),
    }
}

#[test]
fn small_file_parses_names_with_spaces_crlf_cr_and_tabs() {
    let crlf = SMALL.replace('\n', "\r\n");
    let cr = SMALL.replace('\n', "\r");
    for text in [SMALL.to_string(), crlf, cr] {
        let m = parse_bvh(text.as_bytes(), "small").unwrap();
        assert_eq!(m.skeleton().joints()[1].name, "Left Leg");
        assert_eq!(m.frame_count(), 2);
        assert!((m.fps() - 25.0).abs() < 1e-12);
        assert_eq!(m.skeleton().joints()[1].channels[0], Channel::Zrotation);
        assert_eq!(
            m.skeleton().joints()[1].end_sites,
            vec![DVec3::new(0.0, -3.0, 0.0)]
        );
    }
}

/// Issue 18: a file with lone CR line ends (old Mac) names the right line, not line 1.
#[test]
fn errors_in_cr_only_files_name_the_line() {
    let cr = SMALL.replace("11 21", "11 abc").replace('\n', "\r");
    let (line, message) = bvh_error(cr.as_bytes());
    assert_eq!(line, 20, "{message}");
    let nul = SMALL.replace("Frames", "\0Frames").replace('\n', "\r");
    assert_eq!(bvh_error(nul.as_bytes()).0, 17);
}

/// Issue 18: `OFFSET 1e308` (and any number past `MAX_VALUE`) names its file and line.
#[test]
fn numbers_beyond_any_real_file_name_the_line() {
    let (line, message) = bvh_error(
        SMALL
            .replace("OFFSET 1 -2 0", "OFFSET 1e308 -2 0")
            .as_bytes(),
    );
    assert_eq!(line, 8, "{message}");
    assert!(
        message.contains("OFFSET x") && message.contains("beyond"),
        "{message}"
    );
    let (line, message) = bvh_error(SMALL.replace("11 21", "11 -2e12").as_bytes());
    assert_eq!(line, 20, "{message}");
    assert!(
        message.contains("value 5") && message.contains("beyond"),
        "{message}"
    );
}

#[test]
fn bad_inputs_name_the_line() {
    let cases: Vec<(Vec<u8>, usize, &str)> = vec![
        (
            SMALL.as_bytes()[..SMALL.find("JOINT").unwrap()].to_vec(),
            6,
            "file ends inside the header",
        ),
        (
            SMALL.as_bytes()[..SMALL.len() - 8].to_vec(),
            20,
            "cut inside frame 1",
        ),
        (
            SMALL.replace("CHANNELS 3", "CHANNELS 4").into_bytes(),
            9,
            "declares 4 channels but lists 3",
        ),
        (
            SMALL.replace("11 21", "11 abc").into_bytes(),
            20,
            "'abc' is not a number",
        ),
        (
            SMALL.replace("11 21", "11 nan").into_bytes(),
            20,
            "not finite",
        ),
        (
            SMALL.as_bytes()[..SMALL.find("MOTION").unwrap()].to_vec(),
            16,
            "before the MOTION section",
        ),
        (
            SMALL.as_bytes()[..SMALL.find("0 1 2").unwrap()].to_vec(),
            18,
            "no frames",
        ),
        (
            SMALL
                .replace("Xrotation Yrotation\n", "Wrotation Yrotation\n")
                .into_bytes(),
            9,
            "unknown channel name 'Wrotation'",
        ),
        (
            vec![0x7f, 0x45, 0x4c, 0x46, 0xff, 0xfe, 0x00, 0x0a],
            1,
            "invalid UTF-8",
        ),
        (b"\x00\x01\x02binary".to_vec(), 1, "NUL byte"),
        (
            SMALL.replace("OFFSET 1 -2 0", "OFFSET 1 -2").into_bytes(),
            9,
            "not a finite number",
        ),
        (
            SMALL
                .replace("Frame Time: 0.04", "Frame Time: 0")
                .into_bytes(),
            18,
            "not a positive number",
        ),
        (b"".to_vec(), 1, "no HIERARCHY"),
    ];
    for (text, line, needle) in cases {
        let (got_line, message) = bvh_error(&text);
        assert!(
            message.contains(needle),
            "expected '{needle}', got '{message}'"
        );
        assert_eq!(got_line, line, "{message}");
    }
    // Whole rows fewer than the header says: a warning, not an error.
    let fewer = SMALL.replace("Frames: 2", "Frames: 5");
    let m = parse_bvh(fewer.as_bytes(), "fewer").unwrap();
    assert_eq!(m.frame_count(), 2);
    assert_eq!(m.warnings.len(), 1);
}

#[test]
fn resample_120_to_30_takes_every_fourth_frame() {
    let m = read_bvh(&common::data_dir().join("mocap/cmu_cgspeed/01_01.bvh")).unwrap();
    let text = bvh_string(&m);
    let m = parse_bvh(
        text.replace("Frame Time: 0.0083333", "Frame Time: 0.0083333333")
            .as_bytes(),
        "x",
    )
    .unwrap();
    let m = Motion::new(
        "exact",
        m.skeleton().clone(),
        120.0,
        m.translations().to_vec(),
        m.rotations().to_vec(),
    )
    .unwrap();
    let r = m.resample(30.0).unwrap();
    assert_eq!(r.frame_count(), (m.frame_count() - 1) / 4 + 1);
    let n = m.joint_count();
    for f in 0..r.frame_count() {
        for j in 0..n {
            let q = r.rotations()[f * n + j];
            assert!(q.dot(m.rotations()[4 * f * n + j]).abs() > 1.0 - 1e-12);
        }
    }
}

#[test]
fn resample_midpoint_is_the_slerp_halfway() {
    let m = parse_bvh(SMALL.as_bytes(), "small").unwrap();
    let r = m.resample(50.0).unwrap();
    assert_eq!(r.frame_count(), 3);
    let (a, b) = (m.rotations()[1], m.rotations()[3]);
    let half = a.slerp(b, 0.5);
    assert!(r.rotations()[3].dot(half).abs() > 1.0 - 1e-12);
    let t = r.translations()[2];
    assert!((t - DVec3::new(0.5, 1.0, 2.0)).length() < 1e-12);
}

#[test]
fn converted_maps_world_positions_by_the_basis() {
    let m = read_bvh(&common::data_dir().join("mocap/assimp/Boxing_Toes.bvh")).unwrap();
    // Blender's default BVH axes: (x, y, z) -> (x, -z, y), cm -> m.
    let basis = DMat3::from_cols(DVec3::X, DVec3::Z, -DVec3::Y);
    let c = m.converted(basis, 0.01).unwrap();
    for (p, q) in m.world_positions().iter().zip(c.world_positions()) {
        assert!((0.01 * (basis * *p) - q).length() < 1e-9);
    }
    assert!(m
        .converted(DMat3::from_diagonal(DVec3::new(1.0, 1.0, -1.0)), 1.0)
        .is_err());
}

fn arb_motion() -> impl Strategy<Value = Motion> {
    (
        1usize..6,
        1usize..5,
        prop::sample::select(vec!["XYZ", "XZY", "YXZ", "YZX", "ZXY", "ZYX"]),
    )
        .prop_flat_map(|(joints, frames, order)| {
            let offsets = prop::collection::vec(prop::array::uniform3(-50.0f64..50.0), joints);
            let angles =
                prop::collection::vec(prop::array::uniform3(-3.0f64..3.0), joints * frames);
            let root = prop::collection::vec(prop::array::uniform3(-100.0f64..100.0), frames);
            (
                Just(joints),
                Just(frames),
                Just(order),
                offsets,
                angles,
                root,
            )
        })
        .prop_map(|(joints, frames, order, offsets, angles, root)| {
            let axes: Vec<Channel> = order
                .chars()
                .map(|c| Channel::parse(&format!("{c}rotation")).unwrap())
                .collect();
            let skeleton_joints = (0..joints)
                .map(|j| augmg_core::motion::Joint {
                    name: format!("j {j}"),
                    parent: if j == 0 { None } else { Some(j / 2) },
                    offset: DVec3::from_array(offsets[j]),
                    channels: if j == 0 {
                        [
                            vec![Channel::Xposition, Channel::Yposition, Channel::Zposition],
                            axes.clone(),
                        ]
                        .concat()
                    } else {
                        axes.clone()
                    },
                    end_sites: vec![],
                })
                .collect();
            let skeleton = augmg_core::motion::Skeleton::new(skeleton_joints).unwrap();
            let mut t = Vec::new();
            let mut r = Vec::new();
            for f in 0..frames {
                for j in 0..joints {
                    let a = angles[f * joints + j];
                    r.push(DQuat::from_euler(glam::EulerRot::XYZ, a[0], a[1], a[2]));
                    t.push(if j == 0 {
                        DVec3::from_array(root[f]) + DVec3::from_array(offsets[0])
                    } else {
                        DVec3::from_array(offsets[j])
                    });
                }
            }
            Motion::new("p", skeleton, 30.0, t, r).unwrap()
        })
}

proptest! {
    #[test]
    fn written_bvh_reads_back(m in arb_motion()) {
        // The writer emits joints depth-first, so match them by name.
        let back = parse_bvh(bvh_string(&m).as_bytes(), "prop").unwrap();
        prop_assert_eq!(back.frame_count(), m.frame_count());
        let n = m.joint_count();
        let order: Vec<usize> = m.skeleton().joints().iter()
            .map(|j| back.skeleton().index_of(&j.name).unwrap())
            .collect();
        let (wa, wb) = (m.world_positions(), back.world_positions());
        for f in 0..m.frame_count() {
            for (j, &k) in order.iter().enumerate() {
                prop_assert!(m.rotations()[f * n + j].dot(back.rotations()[f * n + k]).abs() > 1.0 - 1e-10);
                let err = (wa[f * n + j] - wb[f * n + k]).length();
                prop_assert!(err < 1e-4, "world error {}", err);
            }
        }
    }

    #[test]
    fn arbitrary_bytes_never_panic(bytes in prop::collection::vec(any::<u8>(), 0..400)) {
        let _ = parse_bvh(&bytes, "fuzz");
    }

    #[test]
    fn truncated_files_error_or_parse_but_never_panic(cut in 0usize..SMALL.len()) {
        let _ = parse_bvh(&SMALL.as_bytes()[..cut], "cut");
    }
}

#[test]
fn clones_resamples_at_the_own_rate_and_graph_clips_share_the_frames() {
    use augmg_core::graph::{ClipDatabase, FrameLabels};
    let path = common::data_dir().join("mocap/deepmimic/bvh/humanoid3d_walk.bvh");
    let m = read_bvh(&path).unwrap();
    let shares = |o: &Motion| {
        o.rotations().as_ptr() == m.rotations().as_ptr()
            && o.translations().as_ptr() == m.translations().as_ptr()
    };
    assert!(shares(&m.clone()));
    let same_rate = m.resample(m.fps()).unwrap();
    assert!(shares(&same_rate));
    assert_eq!(same_rate.rotations(), m.rotations());
    assert!(shares(&m.slice(0, m.frame_count()).unwrap()));
    assert!(!shares(&m.slice(1, m.frame_count()).unwrap()));
    assert!(!shares(&m.resample(2.0 * m.fps()).unwrap()));
    // A clip added at the graph's rate is held once, not copied.
    let mut db = ClipDatabase::new(m.fps()).unwrap();
    db.add(&m, FrameLabels::Whole("walk".into())).unwrap();
    assert!(shares(&db.clips()[0].motion));
}
