//! Fuzzes the URDF loader: any text must give a robot or an error, never a panic; a robot that
//! loads must also evaluate its inverse dynamics without panicking.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    if let Ok(robot) = ctopp::UrdfRobot::from_urdf_str(text, &ctopp::UrdfOptions::default()) {
        use ctopp::Robot;
        let n = robot.dof();
        let (q, mut tau) = (vec![0.1; n], vec![0.0; n]);
        robot.inverse_dynamics(&q, &q, &q, &mut tau);
    }
});
