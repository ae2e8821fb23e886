//! Ctrl-C during `roomtour run`: the first is a soft cancel, the second the hard stop, the
//! third quits at once.

use roomtour_core::Controller;

/// Exit status after a third Ctrl-C (128 + SIGINT, as shells report it).
const QUIT_STATUS: i32 = 130;

/// Handles Ctrl-C for the run `controller` controls. The first cancels the active state
/// ([`Controller::cancel_state`]): its machine follows its `preempted` transition (e.g. to a
/// return to the start), and a mission without one ends `preempted`. The second stops the
/// whole mission ([`Controller::preempt`]; a robot action in flight, such as a Nav2 goal, is
/// cancelled, and the report and trace are still written). The third exits at once.
pub fn on_ctrl_c(controller: Controller) -> tokio::task::JoinHandle<()> {
    tokio::spawn(async move {
        if tokio::signal::ctrl_c().await.is_err() {
            return;
        }
        eprintln!(
            "roomtour: Ctrl-C: cancelling the active state; the mission follows its `preempted` transition, or stops (Ctrl-C again to stop the mission now)"
        );
        controller.cancel_state();
        if tokio::signal::ctrl_c().await.is_err() {
            return;
        }
        eprintln!(
            "roomtour: Ctrl-C again: stopping the mission and cancelling the robot's action (Ctrl-C again to quit at once)"
        );
        controller.preempt();
        if tokio::signal::ctrl_c().await.is_ok() {
            std::process::exit(QUIT_STATUS);
        }
    })
}
