//! Parse → write → parse is lossless: property tests over random skeletons and motions, and the
//! real CMU files.

mod common;

use bevy_motion_graph::formats::Amc;
use bevy_motion_graph::formats::{
    AmcOptions, files_with_extension, only_asf_in, parse_amc, parse_asf, read_amc, read_asf,
    write_amc, write_amc_with, write_asf,
};
use bevy_motion_graph::formats::{AngleUnit, Asf, AsfBone, AsfRoot, Dof, RotationOrder, Units};
use proptest::prelude::*;

const ORDERS: [&str; 6] = ["XYZ", "XZY", "YXZ", "YZX", "ZXY", "ZYX"];
const DOFS: [Dof; 7] = [Dof::Rx, Dof::Ry, Dof::Rz, Dof::Tx, Dof::Ty, Dof::Tz, Dof::L];

fn number() -> impl Strategy<Value = f64> {
    prop_oneof![
        -1000.0..1000.0f64,
        (-1e-12..1e-12f64),
        (-3i32..3).prop_map(f64::from),
    ]
}

fn bone(i: usize) -> impl Strategy<Value = (AsfBone, usize)> {
    (
        proptest::option::of(0i64..1000),
        [number(), number(), number()],
        0.0..100.0f64,
        [number(), number(), number()],
        0..6usize,
        Just(DOFS.to_vec()).prop_shuffle(),
        0..=4usize,
        any::<bool>(),
        proptest::collection::vec((number(), 0.0..90.0f64, any::<bool>()), 7),
        0..=i,
        proptest::option::of("[a-z]{1,8} [0-9.]{1,5}"),
    )
        .prop_map(
            move |(id, direction, length, axis, o, dofs, k, limited, lim, parent, extra)| {
                let dof: Vec<Dof> = dofs[..k].to_vec();
                let limits = if limited {
                    dof.iter()
                        .zip(&lim)
                        .map(|(_, &(lo, w, inf))| {
                            if inf {
                                (f64::NEG_INFINITY, f64::INFINITY)
                            } else {
                                (lo, lo + w)
                            }
                        })
                        .collect()
                } else {
                    Vec::new()
                };
                let extra = extra
                    .map(|e| {
                        let (k, v) = e.split_once(' ').unwrap();
                        vec![(format!("x{k}"), v.to_string())]
                    })
                    .unwrap_or_default();
                (
                    AsfBone {
                        id,
                        name: format!("bone{i}"),
                        direction,
                        length,
                        axis,
                        axis_order: RotationOrder::parse(ORDERS[o]).unwrap(),
                        dof,
                        limits,
                        parent: None,
                        extra,
                    },
                    parent,
                )
            },
        )
}

fn skeleton() -> impl Strategy<Value = Asf> {
    (1..10usize)
        .prop_flat_map(|n| {
            (
                (0..n).map(bone).collect::<Vec<_>>(),
                Just([Dof::Tx, Dof::Ty, Dof::Tz, Dof::Rx, Dof::Ry, Dof::Rz].to_vec())
                    .prop_shuffle(),
                0.05..3.0f64,
                any::<bool>(),
                proptest::collection::vec("[A-Za-z0-9 ,.]{0,30}", 0..3),
                [number(), number(), number()],
                [number(), number(), number()],
                0..6usize,
            )
        })
        .prop_map(
            |(bones, order, length, rad, doc, position, orientation, o)| {
                // Parent index p means "bone p - 1", 0 the root; bone i may only hang below bones < i.
                let mut hierarchy: Vec<(Option<usize>, Vec<usize>)> = Vec::new();
                let mut plain = Vec::new();
                for (i, (b, p)) in bones.into_iter().enumerate() {
                    let parent = if p == 0 || p > i { None } else { Some(p - 1) };
                    match hierarchy.iter_mut().find(|(q, _)| *q == parent) {
                        Some((_, cs)) => cs.push(i),
                        None => hierarchy.push((parent, vec![i])),
                    }
                    plain.push(b);
                }
                let doc = doc
                    .iter()
                    .map(|l| l.trim().to_string())
                    .filter(|l| !l.is_empty() && !l.starts_with(':'))
                    .collect::<Vec<_>>()
                    .join("\n");
                Asf::new(
                    "1.10".into(),
                    "random".into(),
                    Units {
                        mass: 1.0,
                        length,
                        angle: if rad {
                            AngleUnit::Radians
                        } else {
                            AngleUnit::Degrees
                        },
                    },
                    doc,
                    AsfRoot {
                        order,
                        axis: RotationOrder::parse(ORDERS[o]).unwrap(),
                        position,
                        orientation,
                    },
                    plain,
                    hierarchy,
                )
                .unwrap()
            },
        )
}

fn skeleton_and_clip() -> impl Strategy<Value = (Asf, Amc)> {
    skeleton().prop_flat_map(|s| {
        let width = s.channel_count();
        (
            Just(s),
            proptest::collection::vec(number(), width..=width * 6),
            any::<bool>(),
            -5i64..5,
        )
            .prop_map(move |(s, mut values, rad, first)| {
                values.truncate(values.len() / width * width);
                let unit = if rad {
                    AngleUnit::Radians
                } else {
                    AngleUnit::Degrees
                };
                let mut c = Amc::from_channels("", width, values, 120.0, unit).unwrap();
                c.first_frame = first;
                (s, c)
            })
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    #[test]
    fn asf_parse_write_parse_is_lossless(s in skeleton()) {
        let text = write_asf(&s);
        let again = parse_asf(&text).map_err(|e| TestCaseError::fail(format!("{e}\n{text}")))?;
        prop_assert_eq!(&again, &s);
        prop_assert_eq!(write_asf(&again), text);
    }

    #[test]
    fn amc_parse_write_parse_is_lossless((s, c) in skeleton_and_clip()) {
        let s = parse_asf(write_asf(&s)).unwrap();
        let text = write_amc(&c, &s).unwrap();
        let again = parse_amc(&text, &s, &AmcOptions::default())
            .map_err(|e| TestCaseError::fail(format!("{e}\n{text}")))?;
        prop_assert_eq!(&again, &c);
        // Rounded output stays within its rounding.
        let rounded = parse_amc(write_amc_with(&c, &s, Some(6)).unwrap(), &s, &AmcOptions::default()).unwrap();
        for (a, b) in rounded.data().iter().zip(c.data()) {
            prop_assert!((a - b).abs() <= 5.1e-7, "{} vs {}", a, b);
        }
    }
}

#[test]
#[ignore = "needs ../shared/mocap (MOCAP_DIR)"]
fn cmu_files_survive_write_and_reparse_exactly() {
    let subject = common::cmu_16("roundtrip");
    let s = read_asf(only_asf_in(&subject).unwrap()).unwrap();
    let s2 = parse_asf(write_asf(&s)).unwrap();
    assert_eq!(s, s2);
    for path in files_with_extension(&subject, "amc")
        .unwrap()
        .iter()
        .take(10)
    {
        let c = read_amc(path, &s, 120.0).unwrap();
        let c2 = parse_amc(
            write_amc(&c, &s).unwrap(),
            &s,
            &AmcOptions {
                name: c.name.clone(),
                fps: 120.0,
            },
        )
        .unwrap();
        assert_eq!(c, c2, "{}", path.display());
    }
}
