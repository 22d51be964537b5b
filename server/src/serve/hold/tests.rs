use engine::{MissionPhase, Outcome};

use super::{Hold, HoldError};
use crate::serve::drive::Drive;
use crate::serve::status::MissionState;
use crate::serve::test_robot::{real_drive, Clock};

fn fixture() -> (Hold, Drive, Clock) {
    let clock = Clock::new(100.0);
    let drive = real_drive(&clock);
    (Hold::default(), drive, clock)
}

fn state(h: &Hold) -> MissionState {
    h.state(MissionPhase::Exploring)
}

#[test]
fn pause_and_resume() {
    let (mut h, mut d, _) = fixture();
    assert!(h.is_running());
    assert_eq!(state(&h), MissionState::Exploring);
    assert_eq!(h.state(MissionPhase::Improving), MissionState::Improving);
    assert!(matches!(h.resume(&mut d), Err(HoldError::NotPaused)));
    h.pause(&mut d).unwrap();
    assert_eq!(state(&h), MissionState::Paused);
    assert!(h.is_held() && !h.is_running());
    assert!(matches!(h.pause(&mut d), Err(HoldError::AlreadyPaused)));
    h.resume(&mut d).unwrap();
    assert_eq!(state(&h), MissionState::Exploring);
}

#[test]
fn the_estop_holds_and_its_release_leaves_the_mission_paused() {
    let (mut h, mut d, _) = fixture();
    h.engage_estop(&mut d);
    assert_eq!(state(&h), MissionState::Estopped);
    assert!(matches!(h.resume(&mut d), Err(HoldError::Estopped)));
    h.release_estop(&mut d);
    assert_eq!(state(&h), MissionState::Paused, "released is not resumed");
    assert!(!h.is_running());
    h.resume(&mut d).unwrap();
    assert!(h.is_running());
}

#[test]
fn releasing_the_estop_while_paused_stays_held() {
    let (mut h, mut d, clock) = fixture();
    h.pause(&mut d).unwrap();
    h.engage_estop(&mut d);
    clock.set(110.0);
    h.release_estop(&mut d);
    assert!(h.is_held());
    assert_eq!(state(&h), MissionState::Paused);
    clock.set(120.0);
    assert_eq!(d.time_s(), 0.0, "held since the pause at 100 s");
}

#[test]
fn a_fault_holds_until_cleared_and_takes_the_latest_reason() {
    let (mut h, mut d, _) = fixture();
    assert!(!h.clear_fault(&mut d), "nothing to clear");
    assert!(h.set_fault("laser: silent".into(), &mut d));
    assert!(
        !h.set_fault("laser: connecting".into(), &mut d),
        "already faulted"
    );
    assert_eq!(h.fault(), Some("laser: connecting"));
    assert_eq!(state(&h), MissionState::Faulted);
    assert!(h.clear_fault(&mut d));
    assert_eq!(h.fault(), None);
    assert!(h.is_running(), "recovery releases it where it was");
}

#[test]
fn a_fault_cleared_while_estopped_stays_held() {
    let (mut h, mut d, clock) = fixture();
    h.set_fault("base: silent".into(), &mut d);
    h.engage_estop(&mut d);
    assert_eq!(state(&h), MissionState::Estopped, "the e-stop comes first");
    clock.set(105.0);
    assert!(h.clear_fault(&mut d));
    assert!(h.is_held());
    assert_eq!(state(&h), MissionState::Estopped);
    clock.set(110.0);
    assert_eq!(d.time_s(), 0.0);
}

#[test]
fn a_mission_ends_once_and_stays_held() {
    for (end, want) in [
        ("stop", MissionState::Stopped),
        ("complete", MissionState::Complete),
        ("exhausted", MissionState::Complete),
        ("stalled", MissionState::Stalled),
        ("fail", MissionState::Failed),
    ] {
        let (mut h, mut d, _) = fixture();
        h.pause(&mut d).unwrap();
        match end {
            "stop" => h.stop(&mut d).unwrap(),
            "complete" => h.finish(Outcome::Complete, &mut d),
            "exhausted" => h.finish(Outcome::Exhausted, &mut d),
            "stalled" => h.finish(Outcome::Stalled, &mut d),
            _ => h.fail("robot failed: gone".into(), &mut d),
        }
        assert_eq!(state(&h), want, "{end}");
        assert!(!h.is_active() && !h.is_running(), "{end}");
        assert_eq!(h.error().is_some(), end == "fail", "{end}");
        assert!(matches!(h.stop(&mut d), Err(HoldError::NotActive)));
        assert!(matches!(h.pause(&mut d), Err(HoldError::NotActive)));
        assert!(matches!(h.resume(&mut d), Err(HoldError::NotPaused)));
        // An e-stop press and release after the end changes nothing.
        h.engage_estop(&mut d);
        h.release_estop(&mut d);
        assert_eq!(state(&h), want, "{end}");
    }
}

#[test]
fn shutting_down_stops_an_active_mission_only() {
    let (mut h, mut d, _) = fixture();
    h.engage_estop(&mut d);
    h.shut_down(&mut d);
    assert_eq!(state(&h), MissionState::Stopped);
    let (mut h, mut d, _) = fixture();
    h.finish(Outcome::Complete, &mut d);
    h.shut_down(&mut d);
    assert_eq!(state(&h), MissionState::Complete);
}

/// Whatever holds the mission, and however the holds overlap, only the time with none
/// counts as mission time.
#[test]
fn held_time_is_not_mission_time() {
    let (mut h, mut d, clock) = fixture();
    clock.set(110.0);
    assert_eq!(d.time_s(), 10.0);
    h.pause(&mut d).unwrap(); // held from 110 ...
    clock.set(120.0);
    h.set_fault("laser: silent".into(), &mut d);
    clock.set(130.0);
    h.resume(&mut d).unwrap(); // still faulted
    clock.set(140.0);
    assert_eq!(d.time_s(), 10.0);
    h.clear_fault(&mut d); // ... to 140
    clock.set(145.0);
    assert_eq!(d.time_s(), 15.0);
    h.engage_estop(&mut d); // held from 145 ...
    clock.set(150.0);
    h.release_estop(&mut d);
    clock.set(160.0);
    h.resume(&mut d).unwrap(); // ... to 160
    clock.set(162.0);
    assert_eq!(d.time_s(), 17.0);
    h.stop(&mut d).unwrap(); // over at 162: the clock stands from then on
    clock.set(200.0);
    assert_eq!(d.time_s(), 17.0);
}
