//! `mission-control serve`: the server, on loopback by default.

use std::io::Write;
use std::net::SocketAddr;

use anyhow::Context;
use clap::Args;
use drivers::World;

use super::UsageError;
use crate::foxglove::FoxgloveOptions;
use crate::runner::MissionSpec;
use crate::serve::auth::token_weakness;
use crate::serve::listener::ConnectionLimits;
use crate::serve::setup::{Defaults, MissionSetup};
use crate::serve::speed::Speed;
use crate::serve::{is_loopback, RealRobot, ServeConfig, Server};
use engine::Strategy;

#[derive(Debug, Args, Clone)]
pub struct ServeArgs {
    /// Address to listen on. Anything but loopback needs --token.
    #[arg(long, default_value = "127.0.0.1:8080")]
    pub addr: String,
    /// World of the first mission: a built-in name, a world JSON or a map_server YAML.
    #[arg(long, default_value = "pacom")]
    pub world: String,
    /// Simulated time against wall time: 1x, 10x, 2.5, or max (as fast as possible).
    #[arg(long, default_value = "1x")]
    pub speed: String,
    /// Require this token on every request (`Authorization: Bearer TOKEN` or `?token=TOKEN`).
    #[arg(long, env = "MISSION_CONTROL_TOKEN")]
    pub token: Option<String>,
    /// Also accept browser requests from this origin (e.g. http://dashboard:3000); repeatable.
    #[arg(long)]
    pub allow_origin: Vec<String>,
    /// Also serve requests that name this host (e.g. robot.lab.example); IP addresses and
    /// localhost are always served. Repeatable. Other names are refused (DNS rebinding).
    #[arg(long, value_name = "NAME")]
    pub allow_host: Vec<String>,
    /// Connections served at once (default: from the descriptor limit, at most 1024);
    /// past it only the emergency stop is served, on a few reserved slots.
    #[arg(long, value_name = "N")]
    pub max_connections: Option<usize>,
    /// Do not start a mission at launch; wait for one from the page or the API.
    #[arg(long)]
    pub idle: bool,
    /// Missions end where their work ends instead of driving home first (a start request's
    /// `return_home` still chooses for its mission).
    #[arg(long)]
    pub no_return_home: bool,
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// How the sampling strategies choose goals, for every mission of this server: tour (the
    /// default) or paper.
    #[arg(long, default_value = "tour")]
    pub planner: String,
    /// Drive a real robot instead of the simulator: a robot file (YAML, docs/robot-file.md)
    /// naming its driver and wiring. Missions then start only from the page or the API.
    #[arg(long, value_name = "FILE", conflicts_with_all = ["world", "speed"])]
    pub robot: Option<std::path::PathBuf>,
    /// Record every mission into this directory, one MCAP file each, named by date and
    /// mission (docs/mcap.md); created if missing.
    #[arg(long, value_name = "DIR", default_value = "recordings")]
    pub record: std::path::PathBuf,
    /// Do not record missions.
    #[arg(long)]
    pub no_record: bool,
    /// Save every mission's state into this directory (periodically, at every pause and
    /// stop), one folder each (docs/saved-state.md); a server started with an unfinished one
    /// there offers to continue it instead of starting a new mission. Created if missing.
    #[arg(long, value_name = "DIR", default_value = "saved-missions")]
    pub state_dir: std::path::PathBuf,
    /// Do not save missions.
    #[arg(long)]
    pub no_save: bool,
    /// Show a recorded mission (an MCAP file of `run --mcap` or `serve --record`) instead of
    /// simulating one: its frames through the engine at --speed, with pause and resume.
    #[arg(long, value_name = "FILE.mcap", conflicts_with_all = ["robot", "world"])]
    pub replay: Option<std::path::PathBuf>,
    #[command(flatten)]
    pub foxglove: FoxgloveArgs,
}

/// The Foxglove live view (docs/foxglove.md).
#[derive(Debug, Args, Clone)]
pub struct FoxgloveArgs {
    /// Address of the Foxglove WebSocket server (the protocol has no authentication: off
    /// loopback it needs --foxglove-remote).
    #[arg(long, default_value = "127.0.0.1:8765")]
    pub foxglove_addr: String,
    /// No Foxglove server.
    #[arg(long, conflicts_with_all = ["foxglove_addr", "foxglove_remote", "foxglove_commands"])]
    pub no_foxglove: bool,
    /// Serve Foxglove off loopback: anyone who can reach the port sees the mission and may
    /// stop it, token or not (docs/security.md).
    #[arg(long)]
    pub foxglove_remote: bool,
    /// Also offer the Foxglove services that set the robot moving (start, resume, release).
    #[arg(long)]
    pub foxglove_commands: bool,
}

impl Default for FoxgloveArgs {
    fn default() -> Self {
        Self {
            foxglove_addr: "127.0.0.1:8765".into(),
            no_foxglove: false,
            foxglove_remote: false,
            foxglove_commands: false,
        }
    }
}

/// Checks the Foxglove flags: the address, and off loopback the operator's explicit
/// `--foxglove-remote` (the protocol carries no token, so `--token` does not guard it).
pub fn foxglove_options(args: &FoxgloveArgs) -> Result<Option<FoxgloveOptions>, UsageError> {
    if args.no_foxglove {
        return Ok(None);
    }
    let addr: SocketAddr = args.foxglove_addr.parse().map_err(|_| {
        UsageError(format!(
            "--foxglove-addr: {:?} is not an address such as 127.0.0.1:8765",
            args.foxglove_addr
        ))
    })?;
    if !is_loopback(&addr) && !args.foxglove_remote {
        return Err(UsageError(format!(
            "--foxglove-addr {addr} is reachable from other machines, and the Foxglove protocol \
             has no authentication (--token does not guard it): add --foxglove-remote to serve \
             it anyway, or use --no-foxglove"
        )));
    }
    Ok(Some(FoxgloveOptions {
        addr,
        moving_commands: args.foxglove_commands,
    }))
}

impl Default for ServeArgs {
    fn default() -> Self {
        Self {
            addr: "127.0.0.1:8080".into(),
            world: "pacom".into(),
            speed: "1x".into(),
            token: None,
            allow_origin: Vec::new(),
            allow_host: Vec::new(),
            max_connections: None,
            idle: false,
            no_return_home: false,
            seed: 1,
            planner: "tour".into(),
            robot: None,
            foxglove: FoxgloveArgs::default(),
            record: "recordings".into(),
            no_record: false,
            state_dir: "saved-missions".into(),
            no_save: false,
            replay: None,
        }
    }
}

/// Checks the arguments: the address, the token rule, the speed, the world.
pub fn config(
    args: &ServeArgs,
) -> Result<(SocketAddr, ServeConfig, Option<MissionSetup>), UsageError> {
    let addr: SocketAddr = args.addr.parse().map_err(|_| {
        UsageError(format!(
            "--addr: {:?} is not an address such as 127.0.0.1:8080",
            args.addr
        ))
    })?;
    let token = args.token.clone();
    if let Some(why) = token.as_deref().and_then(token_weakness) {
        return Err(UsageError(format!(
            "--token (or MISSION_CONTROL_TOKEN) is too weak to guard a robot: {why}"
        )));
    }
    if let Some(bad) = args
        .allow_host
        .iter()
        .find(|h| h.is_empty() || h.contains([':', '/', ' ']))
    {
        return Err(UsageError(format!(
            "--allow-host: {bad:?} is not a host name (no port, scheme or path)"
        )));
    }
    let mut limits = ConnectionLimits::default();
    if let Some(n) = args.max_connections {
        if !(8..=65_536).contains(&n) {
            return Err(UsageError(format!(
                "--max-connections: {n} is out of range (8 to 65536)"
            )));
        }
        limits.max_connections = n;
    }
    if !is_loopback(&addr) && token.is_none() {
        return Err(UsageError(format!(
            "--addr {addr} is reachable from other machines: this server commands a robot, so give it a --token"
        )));
    }
    let speed = Speed::parse(&args.speed).map_err(|e| UsageError(format!("--speed: {e}")))?;
    let world = World::resolve(&args.world, None).map_err(|e| UsageError(e.to_string()))?;
    let planner = super::parse_planner("--planner", &args.planner)?;
    let mut config = ServeConfig {
        token,
        allowed_origins: args.allow_origin.clone(),
        allowed_hosts: args.allow_host.clone(),
        limits,
        ..ServeConfig::default()
    };
    config.record_dir = (!args.no_record).then(|| args.record.clone());
    config.state_dir = (!args.no_save && args.replay.is_none()).then(|| args.state_dir.clone());
    if let Some(log) = &args.replay {
        crate::recording::source::read_setup(log)
            .map_err(|e| UsageError(format!("--replay: {e}")))?;
        config.replay = Some(log.clone());
    }
    config.defaults = Defaults {
        world: if World::builtin(&args.world).is_some() {
            args.world.clone()
        } else {
            "pacom".into()
        },
        speed,
        planner,
        return_home: !args.no_return_home,
    };
    // A real robot never drives off at launch: the operator starts the mission.
    let initial = (!args.idle && args.robot.is_none()).then(|| {
        let mut spec = MissionSpec::new(world, Strategy::Combined, args.seed);
        spec.max_sim_time_s = f64::MAX;
        spec.engine.planner = planner;
        spec.engine.return_home = !args.no_return_home;
        MissionSetup {
            spec,
            speed,
            continues: None,
        }
    });
    Ok((addr, config, initial))
}

/// Reads and checks the robot file; errors name the file and the field.
pub fn robot_file(path: &std::path::Path) -> Result<drivers::RobotFile, UsageError> {
    drivers::RobotFile::read(path)
        .map_err(|e| UsageError(format!("--robot {}: {e}", path.display())))
}

/// Starts the robot file's driver; it connects in the background.
fn connect_robot(file: &drivers::RobotFile) -> Result<RealRobot, UsageError> {
    let driver = file
        .connect()
        .map_err(|e| UsageError(format!("robot {}: {e}", file.name)))?;
    Ok(RealRobot {
        name: file.name.clone(),
        driver_kind: file.kind().name(),
        driver,
    })
}

/// Starts the Foxglove live view; a failure (its port taken by another server) is a warning:
/// the mission and the page go on without it.
async fn start_foxglove(
    server: &Server,
    options: FoxgloveOptions,
) -> Option<crate::foxglove::FoxgloveView> {
    match crate::foxglove::start(&server.state, options, ::foxglove::Context::new()).await {
        Ok(view) => {
            // The second line of stdout (tests read the port here); a reader that has gone
            // (closed the pipe after the first line) is no reason to fail.
            let _ = writeln!(std::io::stdout(), "foxglove on ws://{}", view.local_addr);
            if !is_loopback(&view.local_addr) {
                tracing::warn!(
                    "Foxglove is served off loopback on {} with no authentication: anyone who \
                     can reach it sees the mission and may stop it (docs/security.md)",
                    view.local_addr
                );
            }
            Some(view)
        }
        Err(e) => {
            tracing::warn!(
                "no Foxglove live view: {e} (start with --foxglove-addr ADDR or --no-foxglove)"
            );
            None
        }
    }
}

/// Runs the server until Ctrl-C or SIGTERM.
pub fn serve(args: &ServeArgs) -> anyhow::Result<()> {
    let (addr, config, mut initial) = config(args)?;
    if let Some(dir) = &config.state_dir {
        std::fs::create_dir_all(dir)
            .map_err(|e| UsageError(format!("--state-dir {}: {e}", dir.display())))?;
        // An unfinished mission is offered instead of starting a new one over it.
        let unfinished = crate::saved_state::listing::list(dir)
            .into_iter()
            .find(|e| !e.finished);
        if let Some(e) = unfinished {
            if initial.take().is_some() {
                eprintln!(
                    "saved mission {} ({}, {:.0} s) can be continued: the page's \"Continue the saved mission\" or POST /api/mission/continue",
                    e.name, e.world, e.saved_at_s
                );
            }
        }
    }
    let foxglove = foxglove_options(&args.foxglove)?;
    let robot_file = args.robot.as_deref().map(robot_file).transpose()?;
    if let Some(dir) = &config.record_dir {
        std::fs::create_dir_all(dir)
            .map_err(|e| UsageError(format!("--record {}: {e}", dir.display())))?;
    }
    tracing_subscriber::fmt()
        .with_env_filter(
            tracing_subscriber::EnvFilter::try_from_default_env()
                .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("info")),
        )
        .with_writer(std::io::stderr)
        // Colours only for a terminal: a log file or journald gets plain text.
        .with_ansi(std::io::IsTerminal::is_terminal(&std::io::stderr()))
        .init();
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .context("starting the async runtime")?;
    runtime.block_on(async move {
        let listener = tokio::net::TcpListener::bind(addr)
            .await
            .with_context(|| format!("listening on {addr}"))?;
        let local = listener.local_addr().context("reading the bound address")?;
        // The first line of stdout, for people and for scripts (tests read the port here).
        println!("listening on http://{local}");
        tracing::info!("open http://{local} in a browser to watch the mission");
        if !is_loopback(&local) && args.allow_host.is_empty() {
            tracing::warn!(
                "requests are served by IP address only: to reach this server by a host name, \
                 start it with --allow-host NAME (other names are refused, docs/security.md)"
            );
        }
        let robot = robot_file.as_ref().map(connect_robot).transpose()?;
        if let Some(r) = &robot {
            tracing::info!(
                "driving the real robot {:?} ({}); start a mission from the page",
                r.name,
                r.driver_kind
            );
        }
        let server = Server::start_with_robot(config, initial, robot)
            .context("starting the mission thread")?;
        let view = match foxglove {
            Some(options) => start_foxglove(&server, options).await,
            None => None,
        };
        let served = crate::serve::run::run_until_signal(listener, server)
            .await
            .context("serving");
        if let Some(view) = view {
            view.stop().await;
        }
        served
    })
}

#[cfg(test)]
mod foxglove_tests {
    use super::*;

    #[test]
    fn foxglove_off_loopback_needs_the_explicit_flag() {
        let mut args = FoxgloveArgs::default();
        let on = foxglove_options(&args).unwrap().unwrap();
        assert_eq!(on.addr.port(), 8765);
        assert!(!on.moving_commands);
        args.foxglove_addr = "0.0.0.0:8765".into();
        let refused = foxglove_options(&args).unwrap_err();
        assert!(refused.0.contains("--foxglove-remote"), "{}", refused.0);
        args.foxglove_remote = true;
        assert!(foxglove_options(&args).unwrap().is_some());
        args.foxglove_addr = "nowhere".into();
        assert!(foxglove_options(&args)
            .unwrap_err()
            .0
            .contains("--foxglove-addr"));
        args.no_foxglove = true;
        assert_eq!(foxglove_options(&args).unwrap(), None);
    }
}
