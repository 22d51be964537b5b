use super::controls::patch;
use crate::serve::speed::Speed;
use crate::serve::test_robot::{real_mission, Clock};

/// Regression: a PATCH of the speed on a paused real robot called `drive.set_held(false)`,
/// ending the mission clock's hold, so the rest of the pause counted as mission time.
#[test]
fn patching_the_speed_of_a_paused_real_robot_keeps_the_pause_out_of_mission_time() {
    let clock = Clock::new(100.0);
    let mut m = real_mission(&clock);
    clock.set(110.0);
    assert_eq!(m.drive.time_s(), 10.0);
    m.hold.pause(&mut m.drive).unwrap();
    clock.set(115.0);
    patch(&mut m, None, Some(Speed::Factor(1.0))).unwrap();
    clock.set(130.0);
    assert_eq!(m.drive.time_s(), 10.0, "still paused: mission time stands");
    m.hold.resume(&mut m.drive).unwrap();
    clock.set(135.0);
    assert_eq!(m.drive.time_s(), 15.0, "the whole pause is left out");
}
