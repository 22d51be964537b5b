//! Why a served mission is held, and whether it is over: the one owner of that state.
//!
//! A mission is held (the robot stopped, the engine fed nothing) while any of three reasons
//! stands: the operator paused it, the emergency stop is engaged, or the robot is faulted (a
//! link down, a sensor silent). Each reason is cleared on its own: resume, release, the links
//! coming back. A mission ends once (stopped, finished, failed) and is held from then on.
//!
//! Every change goes through a method here, which tells the drive when "held" flips
//! ([`Drive::set_held`]): that is what keeps a real robot's mission clock free of the held
//! stretches. The e-stop's latch (`drivers::EstopLatch`) stays the truth for "engaged" that
//! HTTP handlers see; [`Hold`] is the mission's side of it, set by the mission thread when
//! it acts on the latch.

use drivers::DriverError;
use engine::{MissionPhase, Outcome};

use super::drive::Drive;
use super::error::ApiError;
use super::status::MissionState;

/// How a mission ended.
#[derive(Debug, Clone, PartialEq)]
enum End {
    /// By the operator (or the server shutting down).
    Stopped,
    /// The engine is done.
    Finished(Outcome),
    /// The simulator, the robot or the engine failed; the message says how.
    Failed(String),
}

/// A command the hold state refuses, or the robot refusing the stop.
#[derive(Debug, thiserror::Error)]
pub(super) enum HoldError {
    #[error("no mission is running")]
    NotActive,
    #[error("the mission is already paused")]
    AlreadyPaused,
    #[error("no mission is paused")]
    NotPaused,
    #[error("the emergency stop is engaged: release it first (POST /api/mission/release)")]
    Estopped,
    #[error("stopping the robot: {0}")]
    Robot(#[from] DriverError),
}

impl From<HoldError> for ApiError {
    fn from(e: HoldError) -> Self {
        match e {
            HoldError::Robot(_) => ApiError::internal(e.to_string()),
            _ => ApiError::conflict(e.to_string()),
        }
    }
}

/// The hold reasons and the end of one mission.
#[derive(Debug, Default)]
pub(super) struct Hold {
    paused: bool,
    estopped: bool,
    /// Why the robot cannot be used now.
    fault: Option<String>,
    end: Option<End>,
    /// What the drive was last told, so that it hears each change once.
    drive_held: bool,
}

impl Hold {
    /// Not over: exploring, improving, or held.
    pub fn is_active(&self) -> bool {
        self.end.is_none()
    }

    pub fn is_held(&self) -> bool {
        self.paused || self.estopped || self.fault.is_some()
    }

    /// Active and not held: the engine gets frames.
    pub fn is_running(&self) -> bool {
        self.is_active() && !self.is_held()
    }

    pub fn fault(&self) -> Option<&str> {
        self.fault.as_deref()
    }

    /// Why the mission failed, when it did.
    pub fn error(&self) -> Option<&str> {
        match &self.end {
            Some(End::Failed(message)) => Some(message),
            _ => None,
        }
    }

    /// The state reported in the status; the engine's phase tells exploring from improving.
    pub fn state(&self, phase: MissionPhase) -> MissionState {
        match &self.end {
            Some(End::Failed(_)) => MissionState::Failed,
            Some(End::Stopped) => MissionState::Stopped,
            Some(End::Finished(Outcome::Stalled)) => MissionState::Stalled,
            Some(End::Finished(_)) => MissionState::Complete,
            None if self.estopped => MissionState::Estopped,
            None if self.fault.is_some() => MissionState::Faulted,
            None if self.paused => MissionState::Paused,
            None if phase == MissionPhase::Improving => MissionState::Improving,
            None if phase == MissionPhase::OperatorGoal => MissionState::OperatorGoal,
            None if phase == MissionPhase::ReturningHome => MissionState::ReturningHome,
            None => MissionState::Exploring,
        }
    }

    /// The operator's pause: the robot stops (best effort: a driver that cannot send is
    /// down and holds its base itself).
    pub fn pause(&mut self, drive: &mut Drive) -> Result<(), HoldError> {
        if !self.is_active() {
            return Err(HoldError::NotActive);
        }
        if self.paused {
            return Err(HoldError::AlreadyPaused);
        }
        self.paused = true;
        let _ = drive.stop_robot();
        self.sync(drive);
        Ok(())
    }

    /// Ends the pause; the mission goes on unless a fault still holds it. Refused while the
    /// emergency stop is engaged: the release comes first.
    pub fn resume(&mut self, drive: &mut Drive) -> Result<(), HoldError> {
        if self.is_active() && self.estopped {
            return Err(HoldError::Estopped);
        }
        if !self.is_active() || !self.paused {
            return Err(HoldError::NotPaused);
        }
        self.paused = false;
        self.sync(drive);
        Ok(())
    }

    /// The mission thread acts on the engaged latch; it has already sent `Stop` (and keeps
    /// sending it), so nothing is sent from here.
    pub fn engage_estop(&mut self, drive: &mut Drive) {
        self.estopped = true;
        self.sync(drive);
    }

    /// Released is not resumed: an active mission is paused, and the operator says when
    /// the robot moves again.
    pub fn release_estop(&mut self, drive: &mut Drive) {
        if self.is_active() {
            self.estopped = false;
            self.paused = true;
        }
        self.sync(drive);
    }

    /// The robot is faulted for `reason`; returns true when it was not before (the robot is
    /// then stopped). A changed reason while faulted replaces the old one.
    pub fn set_fault(&mut self, reason: String, drive: &mut Drive) -> bool {
        let newly = self.fault.is_none();
        if newly {
            let _ = drive.stop_robot();
        }
        self.fault = Some(reason);
        self.sync(drive);
        newly
    }

    /// Every link is up again; returns true when the robot was faulted. The mission goes on
    /// where it was, unless paused or e-stopped.
    pub fn clear_fault(&mut self, drive: &mut Drive) -> bool {
        let was = self.fault.take().is_some();
        self.sync(drive);
        was
    }

    /// The operator's stop. The mission is over even when the robot did not take the stop.
    pub fn stop(&mut self, drive: &mut Drive) -> Result<(), HoldError> {
        if !self.is_active() {
            return Err(HoldError::NotActive);
        }
        self.end = Some(End::Stopped);
        self.paused = false;
        let sent = drive.stop_robot();
        self.sync(drive);
        sent.map_err(HoldError::Robot)
    }

    /// The server is shutting down: an active mission ends stopped.
    pub fn shut_down(&mut self, drive: &mut Drive) {
        if self.is_active() {
            let _ = self.stop(drive);
        }
    }

    /// The engine is done. It stops the robot itself; this stops it in case it did not.
    pub fn finish(&mut self, outcome: Outcome, drive: &mut Drive) {
        if self.is_active() {
            self.end = Some(End::Finished(outcome));
        }
        let _ = drive.stop_robot();
        self.sync(drive);
    }

    pub fn fail(&mut self, message: String, drive: &mut Drive) {
        self.end = Some(End::Failed(message));
        let _ = drive.stop_robot();
        self.sync(drive);
    }

    /// Tells the drive when "held" (a reason, or the mission over) flips.
    fn sync(&mut self, drive: &mut Drive) {
        let held = self.is_held() || !self.is_active();
        if held != self.drive_held {
            self.drive_held = held;
            drive.set_held(held);
        }
    }
}

#[cfg(test)]
mod tests;
