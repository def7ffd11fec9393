//! `Robot::frame_origins`: the chain drawn as a polyline. Its last point is the tool position
//! of the forward kinematics, and its segments are rigid (a revolute joint turns its frame
//! about its own origin, so consecutive origins keep their distance whatever `q` is).

use std::path::PathBuf;

use ctopp::{Robot, Scara, UrdfOptions, UrdfRobot};
use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};

fn uniform(rng: &mut StdRng, n: usize, r: f64) -> Vec<f64> {
    (0..n).map(|_| rng.random_range(-r..=r)).collect()
}

fn urdf(name: &str, tip: &str) -> UrdfRobot {
    let options = UrdfOptions {
        tip_link: Some(tip.into()),
        ..UrdfOptions::default()
    };
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../examples/urdf")
        .join(name);
    UrdfRobot::from_file(path, &options).unwrap()
}

fn distance(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    (0..3).map(|i| (a[i] - b[i]).powi(2)).sum::<f64>().sqrt()
}

fn segment_lengths(origins: &[[f64; 3]]) -> Vec<f64> {
    origins.windows(2).map(|w| distance(&w[0], &w[1])).collect()
}

#[test]
fn urdf_origins_end_at_the_tool_and_keep_their_link_lengths() {
    for (file, tip) in [("ur5.urdf", "tool0"), ("panda.urdf", "panda_hand_tcp")] {
        let robot = urdf(file, tip);
        let n = robot.dof();
        let rest = robot.frame_origins(&vec![0.0; n]).unwrap();
        assert_eq!(rest.len(), n + 2, "{file}: base, {n} joints, tool");
        assert_eq!(rest[0], [0.0; 3]);
        let lengths = segment_lengths(&rest);
        let mut rng = StdRng::seed_from_u64(5);
        for _ in 0..50 {
            let q = uniform(&mut rng, n, 3.0);
            let origins = robot.frame_origins(&q).unwrap();
            let fk = robot.forward_kinematics(&q).translation.vector;
            let tool = origins[n + 1];
            assert!(
                distance(&tool, &fk.into()) < 1e-12,
                "{file}: {tool:?} vs {fk:?}"
            );
            let zeros = vec![0.0; n];
            let motion = robot.tool_motion(&q, &zeros, &zeros).unwrap();
            assert!(distance(&tool, &motion.position.into()) < 1e-12);
            for (a, b) in segment_lengths(&origins).iter().zip(&lengths) {
                assert!((a - b).abs() < 1e-12, "{file}: a link changed length");
            }
        }
        assert!(robot.frame_origins(&vec![0.0; n + 1]).is_none());
    }
}

#[test]
fn scara_origins_follow_its_closed_form_kinematics() {
    let scara = Scara::seed();
    let kin = scara.tool_kinematics().unwrap();
    let p = scara.params().clone();
    let mut rng = StdRng::seed_from_u64(9);
    for _ in 0..50 {
        let mut q = uniform(&mut rng, 4, 3.0);
        q[3] = rng.random_range(p.stroke.0..=p.stroke.1);
        let origins = scara.frame_origins(&q).unwrap();
        let pose = kin.forward_kinematics(&nalgebra::Vector4::from_column_slice(&q));
        let tool = origins.last().unwrap();
        assert!(distance(tool, &[pose[0], pose[1], pose[2]]) < 1e-12);
        let lengths = segment_lengths(&origins);
        assert!((lengths[0] - p.l0).abs() < 1e-12);
        assert!((lengths[1] - p.lengths[0]).abs() < 1e-12);
        assert!((lengths[2] - p.lengths[1]).abs() < 1e-12);
        assert!((lengths[3] - q[3].abs()).abs() < 1e-12);
    }
    assert!(scara.frame_origins(&[0.0; 3]).is_none());
}

#[test]
fn the_scara_urdf_draws_the_same_tool_point_as_the_built_in_scara() {
    let (a, b) = (urdf("scara.urdf", "tool0"), Scara::seed());
    let q = [0.4, -1.1, 0.3, 0.05];
    let (pa, pb) = (a.frame_origins(&q).unwrap(), b.frame_origins(&q).unwrap());
    assert!(distance(pa.last().unwrap(), pb.last().unwrap()) < 1e-12);
}

#[test]
fn urdf_link_poses_place_every_link_on_its_joint_frame() {
    for (file, tip) in [("ur5.urdf", "tool0"), ("panda.urdf", "panda_hand_tcp")] {
        let robot = urdf(file, tip);
        let n = robot.dof();
        let links = robot.links();
        let mut names: Vec<&str> = links.iter().map(|l| l.name.as_str()).collect();
        names.sort();
        names.dedup();
        assert_eq!(names.len(), links.len(), "{file}: a link listed twice");
        let tip_at = links.iter().position(|l| l.name == tip).unwrap();
        let mut rng = StdRng::seed_from_u64(11);
        for _ in 0..20 {
            let q = uniform(&mut rng, n, 3.0);
            let poses = robot.link_poses(&q).unwrap();
            assert_eq!(poses.len(), links.len());
            let fk = robot.forward_kinematics(&q);
            assert!((poses[tip_at].to_homogeneous() - fk.to_homogeneous()).norm() < 1e-12);
            // the link a movable joint moves starts at that joint's origin
            let origins = robot.frame_origins(&q).unwrap();
            for (l, pose) in links.iter().zip(&poses) {
                if let Some(b) = l
                    .body
                    .filter(|_| l.offset == nalgebra::Isometry3::identity())
                {
                    let o: [f64; 3] = pose.translation.vector.into();
                    assert!(distance(&o, &origins[b + 1]) < 1e-12, "{file}: {}", l.name);
                }
            }
        }
        assert!(robot.link_poses(&vec![0.0; n + 1]).is_none());
    }
}
