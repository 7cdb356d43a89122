//! `skyform serve`: the scenario's agents as MAVLink 2 vehicles on UDP (docs/mavlink.md).
//! Each step the vehicles' state machines turn what clients sent into references for
//! skyform's control chain ([`skyform::sim::External::Setpoint`]); the world steps as in
//! `skyform run` and its outputs are written the same way when the server stops.
//!
//! Clients still send messages the common dialect marks deprecated (SET_MODE,
//! MISSION_ITEM, MISSION_REQUEST); they are answered, hence `allow(deprecated)`.
#![allow(deprecated)]

pub mod agent;
pub mod commands;
pub mod config;
pub mod frames;
pub mod link;
pub mod mission;
pub mod offboard;
pub mod params;
pub mod shaper;
pub mod telemetry;
pub mod vehicle;

pub use self::agent::Agent;
use self::agent::{flush_notices, log_stats};
use self::commands::{handle, Ctx, Lockstep, CMD_STEP};
use self::config::ServeConfig;
use self::link::{Inbound, Link};
use self::params::Params;
use self::telemetry::{Battery, Schedule};
use self::vehicle::Vehicle;
use super::{load, stem, SummaryFile};
use crate::args::{ServeArgs, Speed};
use crate::output::{interrupted, write_json, AtomicDir};
use crate::record::Recorder;
use crate::Failure;
use anyhow::{anyhow, Context};
use mavlink::dialects::common::{MavMessage, MISSION_ITEM_REACHED_DATA};
use mavlink::MavHeader;
use skyform::metrics::MetricsObserver;
use skyform::plant::Kinematics;
use skyform::sim::{External, Observer, Outcome, StepView, World};
use std::io::Write as _;
use std::net::{IpAddr, SocketAddr};
use std::time::{Duration, Instant};

/// Datagrams read per socket per step (the rest wait in the kernel's buffer).
const READS_PER_STEP: usize = 64;

/// `udp:HOST:PORT` → the client's address.
fn parse_endpoint(s: &str) -> anyhow::Result<SocketAddr> {
    let rest = s.strip_prefix("udp:").ok_or_else(|| {
        anyhow!("--mavlink {s}: expected udp:HOST:PORT, e.g. udp:127.0.0.1:14540")
    })?;
    let (host, port) = rest
        .rsplit_once(':')
        .ok_or_else(|| anyhow!("--mavlink {s}: expected udp:HOST:PORT"))?;
    let ip: IpAddr = host
        .parse()
        .map_err(|_| anyhow!("--mavlink {s}: {host} is not an IP address"))?;
    let port: u16 = port
        .parse()
        .map_err(|_| anyhow!("--mavlink {s}: {port} is not a port"))?;
    Ok(SocketAddr::new(ip, port))
}

/// Runs the server; returns the exit code.
pub fn serve(args: ServeArgs) -> Result<u8, Failure> {
    let scenario = load(&args.scenario, &[])?;
    if scenario.variants.len() != 1 {
        return Err(Failure::input(anyhow!(
            "{}: serve flies one variant; this scenario declares {}",
            args.scenario.display(),
            scenario.variants.len()
        )));
    }
    let variant = &scenario.variants[0];
    let file = &variant.file;
    let cfg = ServeConfig::from_table(file.serve.as_ref()).map_err(Failure::input)?;
    let target = parse_endpoint(&args.mavlink).map_err(Failure::input)?;
    if let Some(d) = args.duration {
        if !(d.is_finite() && d > 0.0) {
            return Err(Failure::input(anyhow!(
                "--duration {d}: allowed a number of seconds > 0"
            )));
        }
    }
    let name = if scenario.name.is_empty() {
        stem(&args.scenario)
    } else {
        scenario.name.clone()
    };
    let out = super::default_out(args.out.clone(), &format!("serve-{}", stem(&args.scenario)));
    let dir = AtomicDir::create(&out, args.force).map_err(Failure::input)?;

    let mut world = World::new(file.world_setup());
    let n = world.agents();
    if n > 254 {
        return Err(Failure::input(anyhow!(
            "{n} agents: MAVLink system ids allow at most 254"
        )));
    }
    let dt = world.setup().dt;
    let gravity = file.vehicle.gravity;
    let hover_thrust = file.vehicle.mass * gravity;
    let yaw0 = world.setup().controller.yaw_d;
    let offsets: Vec<_> = world.setup().agents.iter().map(|a| a.offset).collect();
    let origin0 = world.kinematics(0).position;
    let first_local = args
        .local_port
        .unwrap_or_else(|| target.port().wrapping_add(40));
    let bind_ip: IpAddr = if target.ip().is_loopback() {
        target.ip()
    } else {
        IpAddr::from([0, 0, 0, 0])
    };
    let mut agents = Vec::with_capacity(n);
    for i in 0..n {
        let origin = world.kinematics(i).position;
        let geo = cfg.home.shifted(&frames::swap_enu_ned(&(origin - origin0)));
        let mut params = Params::new(dt, n);
        for (k, v) in &cfg.params {
            let _ = params.set(k, *v);
        }
        let sysid = (i + 1) as u8;
        let port = |base: u16| {
            base.checked_add(i as u16)
                .ok_or_else(|| anyhow!("port {base} + {i} is beyond 65535"))
        };
        let to_port = if args.one_port {
            target.port()
        } else {
            port(target.port()).map_err(Failure::input)?
        };
        let local = SocketAddr::new(bind_ip, port(first_local).map_err(Failure::input)?);
        let link = Link::open(local, SocketAddr::new(target.ip(), to_port), sysid)
            .map_err(Failure::input)?;
        println!(
            "agent {i}: system id {sysid}, udp {} -> {}:{to_port}",
            link.local(),
            target.ip()
        );
        agents.push(Agent {
            sysid,
            v: Vehicle::new(i, origin, geo, yaw0, params),
            link,
            schedule: Schedule::new(&cfg.rates),
            battery: Battery::default(),
            misaddressed: 0,
            ignored: 0,
            refused: 0,
        });
    }
    let pace = match (args.lockstep, args.speed) {
        (true, _) => "lockstep (MAV_CMD_USER_1 = 31010 advances param1 s)".to_string(),
        (false, Speed::Max) => "as fast as possible".to_string(),
        (false, Speed::Factor(k)) => format!("{k}x wall clock"),
    };
    println!(
        "serving {n} vehicle(s) of {name}, {pace}; Ctrl-C stops and writes {}",
        out.display()
    );
    let _ = std::io::stdout().flush();

    let obstacles = file.planner.map(|_| file.obstacles.clone());
    let mut metrics = MetricsObserver::new(file.metrics, file.bounds(), obstacles)
        .with_collisions(file.collision_model());
    let mut recorder = Recorder::create(
        dir.path(),
        file.simulation.output_every,
        &file.output,
        &file.obstacles,
    )?;
    let max_steps = args.duration.map(|d| (d / dt).round().max(1.0) as u64);
    let wall0 = Instant::now();
    let mut inbound: Vec<Inbound> = Vec::new();
    let mut notices: Vec<(usize, String)> = Vec::new();
    let mut lock = Lockstep::default();
    let mut owed_ack: Option<(usize, i32, MavHeader)> = None;
    let mut budget: u64 = 0;
    let mut last_beat: Option<Instant> = None;
    let mut last_stats = Instant::now();
    let outcome = 'run: loop {
        let t = world.time();
        let kins: Vec<Kinematics> = (0..n).map(|i| world.kinematics(i)).collect();
        // 1. what the clients sent
        let at_end = max_steps.is_some_and(|m| world.steps() >= m);
        if args.lockstep {
            // the last sample of --duration is taken without waiting for a step command
            while budget == 0 && !at_end {
                if let Some((who, rid, h)) = owed_ack.take() {
                    agents[who].link.send_ack(CMD_STEP, 0, rid, &h);
                    lock.last = Some(rid);
                }
                for (i, a) in agents.iter_mut().enumerate() {
                    inbound.clear();
                    a.link.poll(&mut inbound, READS_PER_STEP);
                    let mut lines = Vec::new();
                    for m in inbound.drain(..) {
                        let mut cx = Ctx {
                            t,
                            clock: t,
                            now: Instant::now(),
                            kin: &kins[i],
                            gravity,
                            dt,
                            lockstep: Some(&mut lock),
                            notices: &mut lines,
                        };
                        handle(a, m, &mut cx);
                    }
                    notices.extend(lines.into_iter().map(|l| (i, l)));
                    if let Some((steps, h, rid)) = lock.pending.take() {
                        budget = steps;
                        owed_ack = Some((i, rid, h));
                    }
                }
                flush_notices(&mut agents, &mut notices, t, args.quiet);
                if interrupted() {
                    break 'run Outcome::Completed { t_end: t };
                }
                if budget == 0 {
                    if last_beat.is_none_or(|b| b.elapsed() >= Duration::from_secs(1)) {
                        last_beat = Some(Instant::now());
                        for a in agents.iter_mut() {
                            let hb = telemetry::heartbeat(&a.v);
                            a.link.send(&hb);
                        }
                    }
                    std::thread::sleep(Duration::from_millis(1));
                }
            }
        } else {
            for (i, a) in agents.iter_mut().enumerate() {
                inbound.clear();
                if a.link.poll(&mut inbound, READS_PER_STEP) == 0 {
                    continue;
                }
                let mut lines = Vec::new();
                for m in inbound.drain(..) {
                    let mut cx = Ctx {
                        t,
                        clock: wall0.elapsed().as_secs_f64(),
                        now: Instant::now(),
                        kin: &kins[i],
                        gravity,
                        dt,
                        lockstep: None,
                        notices: &mut lines,
                    };
                    handle(a, m, &mut cx);
                }
                notices.extend(lines.into_iter().map(|l| (i, l)));
            }
        }
        // 2. the references
        let mut lines = Vec::new();
        let u0 = agents[0].v.step(t, dt, &kins[0], &mut lines);
        notices.extend(lines.drain(..).map(|l| (0, l)));
        let mut external = Vec::with_capacity(n);
        external.push(External::Setpoint {
            reference: agents[0].v.shaper.point(),
            yaw: agents[0].v.yaw,
            u: u0,
        });
        let (leader, followers) = agents.split_at_mut(1);
        let leader = &leader[0];
        for (k, a) in followers.iter_mut().enumerate() {
            let i = k + 1;
            let u = if a.v.independent {
                let u = a.v.step(t, dt, &kins[i], &mut lines);
                notices.extend(lines.drain(..).map(|l| (i, l)));
                u
            } else {
                let mut slot = leader.v.shaper;
                slot.p += offsets[i] - offsets[0];
                a.v.follow(t, &kins[i], &leader.v, slot);
                None
            };
            external.push(External::Setpoint {
                reference: a.v.shaper.point(),
                yaw: a.v.yaw,
                u,
            });
        }
        world
            .set_external(external)
            .map_err(|want| anyhow!("internal: {want} agents expected"))?;
        // 3. the step, observed as `run` observes it
        if let Err(d) = world.evaluate() {
            break Outcome::Diverged(d);
        }
        let view = StepView {
            step: world.steps(),
            t,
            dt,
            samples: world.samples(),
            link: world.network(),
            contacts: world.contacts(),
            crashed: world.crashed(),
            sensed: world.sensed(),
        };
        metrics.observe(&view).map_err(|e| anyhow!(e))?;
        recorder.observe(&view).map_err(|e| anyhow!(e))?;
        // 4. telemetry
        let clock = if args.lockstep {
            t
        } else {
            wall0.elapsed().as_secs_f64()
        };
        let now = Instant::now();
        for (i, a) in agents.iter_mut().enumerate() {
            let thrust = world.samples()[i].thrust;
            a.battery.step(dt, a.v.armed, thrust, hover_thrust);
            for s in a.schedule.due(clock) {
                let m = a.build(s, t, &kins[i]);
                a.link.send(&m);
            }
            let mut out = Vec::new();
            a.v.mission.tick(now, &mut out);
            for seq in std::mem::take(&mut a.v.reached) {
                out.push(MavMessage::MISSION_ITEM_REACHED(
                    MISSION_ITEM_REACHED_DATA { seq },
                ));
                out.push(a.v.mission.current_msg());
            }
            a.send_all(&out);
        }
        flush_notices(&mut agents, &mut notices, t, args.quiet);
        if !args.quiet && last_stats.elapsed() >= Duration::from_secs(5) {
            last_stats = Instant::now();
            log_stats(&agents, t);
        }
        // 5. stop?
        if at_end || interrupted() {
            break Outcome::Completed { t_end: t };
        }
        world.advance();
        budget = budget.saturating_sub(1);
        // 6. pace
        if let (false, Speed::Factor(k)) = (args.lockstep, args.speed) {
            let due = Duration::from_secs_f64(world.time() / k);
            let el = wall0.elapsed();
            if due > el + Duration::from_millis(1) {
                std::thread::sleep(due - el);
            }
        }
    };
    if let Some((who, rid, h)) = owed_ack.take() {
        agents[who].link.send_ack(CMD_STEP, 0, rid, &h);
    }
    metrics.finish(&outcome).map_err(|e| anyhow!(e))?;
    recorder.finish(&outcome).map_err(|e| anyhow!(e))?;
    drop(recorder);
    let mut summary = metrics
        .into_summary()
        .context("internal: no metrics summary")?;
    summary.vf_activations =
        crate::report::merge_activations(&summary.vf_activations, file.output.vf_merge_gap);
    let sf = SummaryFile {
        scenario: &name,
        variant: &variant.name,
        run: &summary,
        parameters: &variant.file,
    };
    write_json(&dir.path().join("summary.json"), &sf)?;
    if super::view::check_replayable(variant).is_ok() {
        super::view::write(dir.path(), None)?;
    }
    let final_path = dir.commit()?;
    if !args.quiet {
        log_stats(&agents, world.time());
    }
    let diverged = matches!(outcome, Outcome::Diverged(_));
    if let Outcome::Diverged(d) = &outcome {
        eprintln!(
            "error: agent {} diverged at t = {} s: {} = {}",
            d.agent, d.t, d.quantity, d.value
        );
    }
    println!("results written to {}", final_path.display());
    Ok(if diverged { crate::exit::DIVERGED } else { 0 })
}
