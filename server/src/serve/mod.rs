//! The mission-control server: an axum app hosting the mission thread (simulator + engine),
//! its REST API, the live WebSocket stream and the operator's page. Only this module (and
//! `export`) knows JSON and WebSocket; the engine stays sans-IO.
//!
//! - [`mission_thread`]: the thread that owns the robot (simulator or real) and the engine;
//!   `served`: one mission; `hold`: why it is held; `drive`: the simulator or a real driver.
//! - [`live`]: what it publishes; [`ws`]: the stream diffing it per client.
//! - [`api`]: REST handlers; [`setup`]: request validation; [`auth`]: token and Origin.

pub mod api;
pub mod auth;
pub mod corrections;
mod drive;
pub mod error;
mod hold;
mod known_map;
pub mod listener;
pub mod live;
pub mod map_reads;
pub mod messages;
pub mod mission_thread;
pub mod openapi;
pub mod operator_api;
mod operator_events;
pub mod page_config;
pub mod parameters;
pub(crate) mod publish;
mod recent_events;
pub mod recordings;
pub mod report;
mod reserved;
mod rooms_worker;
pub mod run;
pub mod saved_api;
mod served;
pub mod setup;
pub mod snapshot;
pub mod speed;
pub mod status;
#[cfg(test)]
mod test_robot;
pub mod web;
pub mod ws;
pub mod zones;

use std::net::SocketAddr;
use std::sync::Arc;

use axum::extract::DefaultBodyLimit;
use axum::routing::{get, post, put};
use axum::Router;
use tokio::sync::{broadcast, watch};

use api::ask as api_ask;
use live::Live;
use messages::EventMsg;
pub use mission_thread::RealRobot;
use mission_thread::{Control, MissionThread};
use setup::{Defaults, MissionSetup};
use speed::Speed;

use crate::snapshot::service::RenderService;

/// Every route, for the OpenAPI test.
pub const ROUTES: &[&str] = &[
    "/api/health",
    "/api/worlds",
    "/api/mission",
    "/api/mission/start",
    "/api/mission/stop",
    "/api/mission/pause",
    "/api/mission/resume",
    "/api/mission/estop",
    "/api/mission/release",
    "/api/mission/report",
    "/api/mission/goto",
    "/api/mission/explore",
    "/api/mission/home",
    "/api/home",
    "/api/mission/pose",
    "/api/map",
    "/api/map.pgm",
    "/api/map.yaml",
    "/api/map.png",
    "/api/openapi.json",
    "/api/recordings",
    "/api/recordings/{name}",
    "/api/saved",
    "/api/mission/continue",
    "/api/zones",
    "/api/zones/{id}",
    "/api/objects/{id}",
    "/api/objects/{id}/confirm",
    "/api/objects/{id}/label",
    "/api/rooms/{id}/name",
    "/api/rooms/merge",
    "/api/rooms/{id}/split",
    "/api/corrections",
    "/ws",
];

/// Request bodies are small JSON objects; anything larger is refused (413).
pub const BODY_LIMIT_BYTES: usize = 16 * 1024;

#[derive(Debug, Clone)]
pub struct ServeConfig {
    pub token: Option<String>,
    /// Origins allowed besides the server's own.
    pub allowed_origins: Vec<String>,
    /// Host names served besides IP addresses and `localhost` (`--allow-host`).
    pub allowed_hosts: Vec<String>,
    /// Connections held, deadlines, the e-stop's reserved slots.
    pub limits: listener::ConnectionLimits,
    /// Messages queued per stream client before it counts as behind.
    pub client_queue: usize,
    pub defaults: Defaults,
    /// `serve --record DIR`: one mission log per mission there (docs/mcap.md).
    pub record_dir: Option<std::path::PathBuf>,
    /// `serve --replay FILE`: missions play this log back (docs/mcap.md).
    pub replay: Option<std::path::PathBuf>,
    /// `serve --state-dir DIR`: every mission saved there, to continue it after a restart
    /// (docs/saved-state.md); `None`: not saved.
    pub state_dir: Option<std::path::PathBuf>,
}

impl Default for ServeConfig {
    fn default() -> Self {
        Self {
            token: None,
            allowed_origins: Vec::new(),
            allowed_hosts: Vec::new(),
            limits: listener::ConnectionLimits::default(),
            client_queue: 512,
            defaults: Defaults {
                world: "pacom".into(),
                speed: Speed::Factor(1.0),
                planner: engine::EngineConfig::default().planner,
                return_home: true,
            },
            record_dir: None,
            replay: None,
            state_dir: None,
        }
    }
}

#[derive(Debug)]
pub struct AppState {
    pub config: ServeConfig,
    pub defaults: Defaults,
    pub controls: std::sync::mpsc::SyncSender<Control>,
    pub live: watch::Receiver<Arc<Live>>,
    pub events: broadcast::Sender<Arc<EventMsg>>,
    /// Flips to true when the server shuts down; stream clients then close.
    pub shutdown: watch::Receiver<bool>,
    /// PNG snapshots, rendered on their own thread.
    pub render: RenderService,
    /// The emergency stop, engaged by `POST /api/mission/estop` before the mission thread
    /// hears.
    pub estop: Arc<drivers::EstopLatch>,
    /// The real robot's own way to stop from any thread (see `RobotDriver::stop_handle`):
    /// the press reaches it from the handler, whatever the mission thread is doing.
    pub stop_handle: Option<drivers::StopHandle>,
    /// The real robot's name, when the server drives one (`serve --robot`).
    pub robot: Option<String>,
    /// `GET /api/map`'s last build.
    pub map_cache: map_reads::MapCache,
    /// What the stream's `hello` tells the page about this server's robot and strategies.
    pub page_config: page_config::PageConfig,
    /// The camera's mount on the served robot, for the Foxglove view's frames.
    pub head_in_robot: drivers::Pose2,
    /// Add to a `foxglove::Context` (`context.add_sink(...)`) to record its channels into
    /// each mission's log (docs/mcap.md); the mission thread attaches every new recorder.
    pub recording_sink: Arc<crate::recording::McapSink>,
    /// What the saved-state writer has done (`GET /api/saved`); `None` under `--no-save`.
    pub saves: Option<Arc<crate::saved_state::writer::WriterCounts>>,
}

/// The running mission thread and the state the router needs.
#[derive(Debug)]
pub struct Server {
    pub state: Arc<AppState>,
    shutdown: watch::Sender<bool>,
    thread: Option<std::thread::JoinHandle<()>>,
    render_thread: Option<std::thread::JoinHandle<()>>,
}

impl Server {
    /// Starts the mission thread over the simulator, and a first mission when `initial` is
    /// given.
    pub fn start(config: ServeConfig, initial: Option<MissionSetup>) -> std::io::Result<Server> {
        Self::start_with_robot(config, initial, None)
    }

    /// Starts the mission thread over `robot` (the simulator when `None`).
    pub fn start_with_robot(
        config: ServeConfig,
        initial: Option<MissionSetup>,
        robot: Option<RealRobot>,
    ) -> std::io::Result<Server> {
        let (controls, controls_rx) = std::sync::mpsc::sync_channel(64);
        // What a client reads before the mission thread's first publication: already the
        // right robot (not yet up) and speed.
        let first = Live {
            status: Arc::new(status::MissionStatus {
                speed: config.defaults.speed,
                robot: robot
                    .as_ref()
                    .map_or_else(Default::default, |r| status::RobotStatus {
                        driver: r.driver_kind,
                        name: r.name.clone(),
                        ok: false,
                        devices: Vec::new(),
                    }),
                ..Default::default()
            }),
            ..Live::default()
        };
        let (live_tx, live_rx) = watch::channel(Arc::new(first));
        let (events, _) = broadcast::channel(256);
        let (shutdown, shutdown_rx) = watch::channel(false);
        let estop = Arc::new(drivers::EstopLatch::new());
        let robot_name = robot.as_ref().map(|r| r.name.clone());
        let stop_handle = robot.as_ref().and_then(|r| r.driver.stop_handle());
        // The robot every mission of this server drives: the real one, or the simulator's
        // (served missions keep `SimConfig`'s robot).
        let sim_robot = drivers::SimConfig::default().robot;
        let spec = robot.as_ref().map_or(&sim_robot, |r| r.driver.spec());
        let page_config = page_config::PageConfig::new(spec);
        let head_in_robot = spec.camera.head_in_robot;
        let mut thread = MissionThread::new(
            controls_rx,
            live_tx,
            events.clone(),
            config.defaults.speed,
            robot,
            estop.clone(),
        )?;
        thread.record_into(config.record_dir.clone());
        let recording_sink = crate::recording::McapSink::detached();
        thread.record_sink(recording_sink.clone());
        thread.replay_from(config.replay.clone());
        thread.save_into(config.state_dir.clone())?;
        let saves = thread.save_counts();
        let thread = std::thread::Builder::new()
            .name("mission".into())
            .spawn(move || thread.run())?;
        if let Some(setup) = initial {
            let (tx, _rx) = tokio::sync::oneshot::channel();
            // The queue is empty: this cannot be full.
            let _ = controls.try_send(Control::Start(Box::new(setup), tx));
        }
        let (render, render_thread) = RenderService::spawn()?;
        let state = Arc::new(AppState {
            defaults: config.defaults.clone(),
            config,
            controls,
            live: live_rx,
            events,
            shutdown: shutdown_rx,
            render,
            estop,
            stop_handle,
            robot: robot_name,
            map_cache: map_reads::MapCache::default(),
            page_config,
            head_in_robot,
            recording_sink,
            saves,
        });
        Ok(Server {
            state,
            shutdown,
            thread: Some(thread),
            render_thread: Some(render_thread),
        })
    }

    /// Without waiting: the mission thread stops the robot and ends, stream clients close.
    pub fn begin_shutdown(&self) {
        let _ = self.shutdown.send(true);
        // A full queue means the thread is busy; `stop` then waits for it to drain.
        let _ = self.state.controls.try_send(Control::Shutdown);
    }

    /// Stops the robot, ends the stream clients and the mission thread, and waits for it.
    pub fn stop(&mut self) {
        let _ = self.shutdown.send(true);
        let _ = self.state.controls.send(Control::Shutdown);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
        if let Some(t) = self.render_thread.take() {
            self.state.render.shutdown();
            let _ = t.join();
        }
    }

    /// A handle that can begin the shutdown from a signal handler.
    pub fn shutdown_handle(&self) -> ShutdownHandle {
        ShutdownHandle {
            shutdown: self.shutdown.clone(),
            controls: self.state.controls.clone(),
        }
    }
}

#[derive(Debug, Clone)]
pub struct ShutdownHandle {
    shutdown: watch::Sender<bool>,
    controls: std::sync::mpsc::SyncSender<Control>,
}

impl ShutdownHandle {
    pub fn begin(&self) {
        let _ = self.shutdown.send(true);
        let _ = self.controls.try_send(Control::Shutdown);
    }
}

impl Drop for Server {
    fn drop(&mut self) {
        self.stop();
    }
}

/// The router: REST under `/api`, the stream at `/ws`, the page at `/`.
pub fn app(state: Arc<AppState>) -> Router {
    Router::new()
        .route("/api/health", get(api::health))
        .route("/api/worlds", get(api::worlds))
        .route("/api/mission", get(api::mission).patch(api::patch))
        .route("/api/mission/start", post(api::start))
        .route("/api/mission/stop", post(api::stop))
        .route("/api/mission/pause", post(api::pause))
        .route("/api/mission/resume", post(api::resume))
        .route("/api/mission/estop", post(api::estop))
        .route("/api/mission/release", post(api::release))
        .route("/api/mission/report", get(report::mission_report))
        .route(
            "/api/mission/goto",
            post(operator_api::go_to).delete(operator_api::cancel),
        )
        .route("/api/mission/explore", post(operator_api::explore))
        .route("/api/mission/home", post(operator_api::return_home))
        .route("/api/home", put(operator_api::set_home))
        .route("/api/mission/pose", put(operator_api::set_pose))
        .route(
            "/api/parameters",
            get(parameters::get_parameters).patch(parameters::patch_parameters),
        )
        .route("/api/map", get(map_reads::map))
        .route("/api/map.pgm", get(map_reads::map_pgm))
        .route("/api/map.yaml", get(map_reads::map_yaml))
        .route("/api/map.png", get(snapshot::map_png))
        .route("/api/openapi.json", get(api::openapi))
        .route("/api/recordings", get(recordings::list))
        .route("/api/recordings/{name}", get(recordings::download))
        .route("/api/saved", get(saved_api::list))
        .route("/api/mission/continue", post(saved_api::continue_mission))
        .route(
            "/api/zones",
            get(zones::get_zones)
                .put(zones::put_zones)
                .post(zones::post_zone),
        )
        .route("/api/zones/{id}", axum::routing::delete(zones::delete_zone))
        // The operator's corrections of the map (serve/corrections.rs).
        .route(
            "/api/objects/{id}",
            axum::routing::delete(corrections::delete_object),
        )
        .route(
            "/api/objects/{id}/confirm",
            post(corrections::confirm_object),
        )
        .route("/api/objects/{id}/label", put(corrections::relabel_object))
        .route("/api/rooms/{id}/name", put(corrections::rename_room))
        .route("/api/rooms/merge", post(corrections::merge_rooms))
        .route("/api/rooms/{id}/split", post(corrections::split_room))
        .route("/api/corrections", get(corrections::list))
        .route("/api/{*rest}", get(api::not_found).post(api::not_found))
        .route("/ws", get(api::ws))
        .route("/", get(web::index))
        .route("/{file}", get(web::asset))
        .layer(axum::middleware::from_fn_with_state(
            state.clone(),
            auth::guard,
        ))
        .layer(axum::middleware::from_fn(error::json_errors))
        .layer(DefaultBodyLimit::max(BODY_LIMIT_BYTES))
        .with_state(state)
}

/// What a reserved connection slot serves once the connection limit is reached: the
/// emergency stop, behind the same checks; anything else is 503 (see `listener`).
pub fn reserved_app(state: Arc<AppState>) -> Router {
    Router::new()
        .route("/api/mission/estop", post(api::estop))
        .fallback(api::at_connection_limit)
        .layer(axum::middleware::from_fn_with_state(
            state.clone(),
            auth::guard,
        ))
        .layer(axum::middleware::from_fn(error::json_errors))
        .layer(DefaultBodyLimit::max(BODY_LIMIT_BYTES))
        .with_state(state)
}

/// Whether an address is loopback: only then may the server run without a token.
pub fn is_loopback(addr: &SocketAddr) -> bool {
    addr.ip().is_loopback()
}
