//! The command language for driving a served chain by hand: move limp
//! servos, inject faults, attach and detach servos. `armctl sim` reads it
//! on standard input; tests can use it directly.

use crate::chain::Chain;
use crate::servo::{Fault, Servo};
use crate::table::Model;
use std::time::Duration;

/// The commands, for `--help` and the `help` command.
pub const HELP: &str = "\
Commands (one per line):
  list                         servos: id, model, baud, torque, position, goal, errors
  move ID TICKS                turn a limp servo by hand to TICKS (0..4095)
  path ID TICKS... over MS     move a limp or lightly held servo by hand through TICKS... in MS ms
  poses FILE                   move limp servos by hand through a file of timed poses, one a line:
                               `T_MS ID:TICKS [ID:TICKS...]` (T_MS from now, increasing)
  fault ID overload|overheating|voltage
                               set a hardware error (torque goes off if Shutdown lists it;
                               a reboot clears it, on Feetech torque on again once the
                               cause is gone; a restart of the simulator is a power cycle)
  drop ID [N]                  drop the servo's next N replies (default 1)
  corrupt ID [N]               send its next N replies with a wrong CRC
  delay ID MS [N]              send its next N replies MS milliseconds late
  absent ID                    take the servo off the bus (it hears and answers nothing)
  present ID                   put it back
  obstruct ID TICKS            put an object in the servo's way at TICKS (actual): a
                               move into it stops there, pressing at the current limit
  clear ID                     take the object away
  firmware ID VERSION          give the servo another Firmware Version (below 45: no
                               Fast Sync Read)
  detach ID                    unplug the servo
  attach MODEL ID BAUD [TICKS] plug in a configured servo
  factory MODEL [TICKS]        plug in a factory-new servo (id 1; 57600 baud, Feetech 1000000)
  trace on|off                 print every packet received
  count                        how many packets the chain has received
  help                         this list
  quit                         stop serving";

/// Servos' paths by hand: each servo's id and its waypoints (an offset
/// from now, a position in ticks).
pub type HandPaths = Vec<(u8, Vec<(Duration, i64)>)>;

/// A parsed command.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Command {
    /// Print the servos.
    List,
    /// Turn a limp servo by hand.
    Move {
        /// Which.
        id: u8,
        /// Where to, ticks.
        ticks: i64,
    },
    /// Move limp servos by hand through timed waypoints.
    Path {
        /// Each servo's waypoints.
        paths: HandPaths,
    },
    /// Move limp servos by hand through the timed poses of a file.
    Poses {
        /// The file.
        file: std::path::PathBuf,
    },
    /// Set a hardware error.
    Fault {
        /// Which servo.
        id: u8,
        /// The fault.
        fault: Fault,
    },
    /// Drop the next replies.
    Drop {
        /// Which servo.
        id: u8,
        /// How many.
        count: u32,
    },
    /// Corrupt the next replies.
    Corrupt {
        /// Which servo.
        id: u8,
        /// How many.
        count: u32,
    },
    /// Delay the next replies.
    Delay {
        /// Which servo.
        id: u8,
        /// By how much.
        by: Duration,
        /// How many.
        count: u32,
    },
    /// Take a servo off the bus, or put it back.
    Absent {
        /// Which servo.
        id: u8,
        /// Off (true) or back (false).
        absent: bool,
    },
    /// Put an object in a servo's way (a gripper closing on something).
    Obstruct {
        /// Which servo.
        id: u8,
        /// Where, actual ticks.
        ticks: i64,
    },
    /// Take the object away.
    Clear {
        /// Which servo.
        id: u8,
    },
    /// Set a servo's Firmware Version.
    Firmware {
        /// Which servo.
        id: u8,
        /// The version.
        version: u8,
    },
    /// Unplug a servo.
    Detach {
        /// Which.
        id: u8,
    },
    /// Plug in a servo.
    Attach {
        /// Model.
        model: Model,
        /// Id.
        id: u8,
        /// Baud, bits/s.
        baud: u32,
        /// Shaft position, ticks.
        ticks: i64,
    },
    /// Turn packet tracing on or off.
    Trace(bool),
    /// Say how many packets have been received.
    Count,
    /// Print the help.
    Help,
    /// Stop serving.
    Quit,
}

fn number<T: std::str::FromStr>(word: Option<&str>, what: &str) -> Result<T, String> {
    let w = word.ok_or_else(|| format!("missing {what}"))?;
    w.parse()
        .map_err(|_| format!("`{w}` is not a valid {what}"))
}

fn model(word: Option<&str>) -> Result<Model, String> {
    let w = word.ok_or("missing model")?;
    Model::by_name(w).ok_or_else(|| {
        let names: Vec<&str> = Model::ALL.iter().map(|m| m.name).collect();
        format!("unknown model `{w}` (known: {})", names.join(", "))
    })
}

/// Parses one line. Blank lines and `#` comments give `Ok(None)`.
pub fn parse(line: &str) -> Result<Option<Command>, String> {
    let line = line.split('#').next().unwrap_or("").trim();
    let mut words = line.split_whitespace();
    let Some(verb) = words.next() else {
        return Ok(None);
    };
    let cmd = match verb {
        "list" | "ls" => Command::List,
        "move" => Command::Move {
            id: number(words.next(), "id")?,
            ticks: number(words.next(), "tick count")?,
        },
        "path" => path(&mut words)?,
        "poses" => Command::Poses {
            file: words.next().ok_or("poses FILE: missing the file")?.into(),
        },
        "fault" => Command::Fault {
            id: number(words.next(), "id")?,
            fault: fault(words.next())?,
        },
        "drop" | "corrupt" | "delay" => reply_fault(verb, &mut words)?,
        "absent" => Command::Absent {
            id: number(words.next(), "id")?,
            absent: true,
        },
        "present" => Command::Absent {
            id: number(words.next(), "id")?,
            absent: false,
        },
        "obstruct" => Command::Obstruct {
            id: number(words.next(), "id")?,
            ticks: number(words.next(), "tick count")?,
        },
        "clear" => Command::Clear {
            id: number(words.next(), "id")?,
        },
        "firmware" => Command::Firmware {
            id: number(words.next(), "id")?,
            version: number(words.next(), "firmware version")?,
        },
        "detach" => Command::Detach {
            id: number(words.next(), "id")?,
        },
        "attach" => Command::Attach {
            model: model(words.next())?,
            id: number(words.next(), "id")?,
            baud: number(words.next(), "baud rate")?,
            ticks: words
                .next()
                .map_or(Ok(2048), |w| number(Some(w), "tick count"))?,
        },
        "factory" => Command::Attach {
            model: model(words.next())?,
            id: 1,
            baud: 57_600,
            ticks: words
                .next()
                .map_or(Ok(2048), |w| number(Some(w), "tick count"))?,
        },
        "trace" => match words.next() {
            Some("on") => Command::Trace(true),
            Some("off") => Command::Trace(false),
            _ => return Err("trace takes `on` or `off`".into()),
        },
        "count" => Command::Count,
        "help" | "?" => Command::Help,
        "quit" | "exit" => Command::Quit,
        other => return Err(format!("unknown command `{other}` (try `help`)")),
    };
    if let Some(extra) = words.next() {
        return Err(format!("unexpected `{extra}` after the command"));
    }
    Ok(Some(cmd))
}

/// `path ID TICKS... over MS`: the positions spread evenly over the time.
fn path<'a>(words: &mut impl Iterator<Item = &'a str>) -> Result<Command, String> {
    let id = number(words.next(), "id")?;
    let mut ticks: Vec<i64> = Vec::new();
    loop {
        match words.next() {
            Some("over") => break,
            Some(w) => ticks.push(number(Some(w), "tick count")?),
            None => return Err("path ID TICKS... over MS: missing `over MS`".into()),
        }
    }
    let ms: u64 = number(words.next(), "duration in ms")?;
    if ticks.is_empty() {
        return Err("path ID TICKS... over MS: no positions given".into());
    }
    let n = ticks.len() as u64;
    let waypoints = ticks
        .into_iter()
        .enumerate()
        .map(|(i, t)| (Duration::from_millis(ms * (i as u64 + 1) / n), t))
        .collect();
    Ok(Command::Path {
        paths: vec![(id, waypoints)],
    })
}

/// A fault's name: `overload`, `overheating` or `voltage`.
fn fault(word: Option<&str>) -> Result<Fault, String> {
    match word {
        Some("overload") => Ok(Fault::Overload),
        Some("overheating") => Ok(Fault::Overheating),
        Some("voltage") => Ok(Fault::InputVoltage),
        Some(other) => Err(format!(
            "unknown fault `{other}` (overload, overheating, voltage)"
        )),
        None => Err("missing fault (overload, overheating, voltage)".into()),
    }
}

/// `drop ID [N]`, `corrupt ID [N]`, `delay ID MS [N]`: what the next N
/// replies of a servo suffer.
fn reply_fault<'a>(
    verb: &str,
    words: &mut impl Iterator<Item = &'a str>,
) -> Result<Command, String> {
    Ok(match verb {
        "drop" | "corrupt" => {
            let id = number(words.next(), "id")?;
            let count = words.next().map_or(Ok(1), |w| number(Some(w), "count"))?;
            if verb == "drop" {
                Command::Drop { id, count }
            } else {
                Command::Corrupt { id, count }
            }
        }
        "delay" => {
            let id = number(words.next(), "id")?;
            let ms: u64 = number(words.next(), "delay in ms")?;
            let count = words.next().map_or(Ok(1), |w| number(Some(w), "count"))?;
            Command::Delay {
                id,
                by: Duration::from_millis(ms),
                count,
            }
        }
        _ => return Err(format!("unknown command `{verb}` (try `help`)")),
    })
}

fn servo(chain: &mut Chain, id: u8) -> Result<&mut Servo, String> {
    chain
        .servo_mut(id)
        .ok_or_else(|| format!("no servo with id {id} on the bus"))
}

/// The `list` table.
pub fn list(chain: &Chain) -> String {
    let mut out = String::from("  id  model        baud     torque  position  goal  hw error\n");
    for s in chain.servos() {
        let absent = if s.reply_faults.absent {
            "  (absent)"
        } else {
            ""
        };
        out.push_str(&format!(
            "{:>4}  {:<11}  {:>7}  {:<6}  {:>8}  {:>4}  0x{:02X}{absent}\n",
            s.id(),
            s.model().name,
            s.baud(),
            if s.torque_on() { "on" } else { "off" },
            s.present_position(),
            s.goal_position(),
            s.hardware_error()
        ));
    }
    out
}

/// A file of timed poses (`T_MS ID:TICKS …` a line, `#` comments), as
/// each servo's waypoints; every time later than the one before.
pub fn timed_poses(text: &str) -> Result<HandPaths, String> {
    let mut paths: HandPaths = Vec::new();
    let mut last_ms: Option<u64> = None;
    for (i, line) in text.lines().enumerate() {
        let line = line.split('#').next().unwrap_or("").trim();
        if line.is_empty() {
            continue;
        }
        let at = |e: String| format!("line {}: {e}", i + 1);
        let mut words = line.split_whitespace();
        let ms: u64 = number(words.next(), "time in ms").map_err(at)?;
        if last_ms.is_some_and(|l| ms <= l) {
            return Err(at(format!("{ms} ms is not after the line before")));
        }
        last_ms = Some(ms);
        for w in words {
            let (id, ticks) = w
                .split_once(':')
                .ok_or_else(|| at(format!("`{w}` is not ID:TICKS")))?;
            let id: u8 = number(Some(id), "id").map_err(at)?;
            let ticks: i64 = number(Some(ticks), "tick count").map_err(at)?;
            if !(0..=4095).contains(&ticks) {
                return Err(at(format!("{ticks} is outside 0..4095")));
            }
            let point = (Duration::from_millis(ms), ticks);
            match paths.iter_mut().find(|(i, _)| *i == id) {
                Some((_, p)) => p.push(point),
                None => paths.push((id, vec![point])),
            }
        }
    }
    if paths.is_empty() {
        return Err("no poses in the file".into());
    }
    Ok(paths)
}

/// Starts each servo's path by hand, all or none: every servo there and
/// limp, every position in range.
fn follow_paths(chain: &mut Chain, paths: &HandPaths) -> Result<String, String> {
    for (id, points) in paths {
        let s = servo(chain, *id)?;
        if !s.yields_to_hand() {
            return Err(format!("servo {id} has torque on and holds its position"));
        }
        if let Some((_, t)) = points.iter().find(|(_, t)| !(0..=4095).contains(t)) {
            return Err(format!("{t} is outside 0..4095"));
        }
    }
    let mut longest = Duration::ZERO;
    for (id, points) in paths {
        servo(chain, *id)?.follow_by_hand(points);
        longest = longest.max(points.last().map_or(Duration::ZERO, |p| p.0));
    }
    let ids: Vec<String> = paths.iter().map(|(id, _)| id.to_string()).collect();
    Ok(format!(
        "servo(s) {} moving by hand for {} ms",
        ids.join(", "),
        longest.as_millis()
    ))
}

/// What servo `s`'s next replies suffer (`drop`, `corrupt`, `delay`), or
/// whether it is on the bus (`absent`, `present`), and what was done.
fn reply_faults(s: &mut Servo, cmd: &Command) -> String {
    match cmd {
        Command::Drop { id, count } => {
            s.reply_faults.drop = *count;
            format!("servo {id}: dropping its next {count} replies")
        }
        Command::Corrupt { id, count } => {
            s.reply_faults.corrupt = *count;
            format!("servo {id}: corrupting its next {count} replies")
        }
        Command::Delay { id, by, count } => {
            s.reply_faults.delay = (*count, *by);
            format!(
                "servo {id}: delaying its next {count} replies by {} ms",
                by.as_millis()
            )
        }
        Command::Absent { id, absent } => {
            s.reply_faults.absent = *absent;
            format!(
                "servo {id} is {}",
                if *absent {
                    "off the bus"
                } else {
                    "back on the bus"
                }
            )
        }
        _ => String::new(),
    }
}

/// Carries out a command on the chain and says what happened. `Trace`,
/// `Help` and `Quit` concern the caller and change nothing here.
pub fn apply(chain: &mut Chain, cmd: &Command) -> Result<String, String> {
    match cmd {
        Command::List => Ok(list(chain)),
        Command::Path { paths } => follow_paths(chain, paths),
        Command::Poses { file } => {
            let text =
                std::fs::read_to_string(file).map_err(|e| format!("{}: {e}", file.display()))?;
            let paths = timed_poses(&text).map_err(|e| format!("{}: {e}", file.display()))?;
            follow_paths(chain, &paths)
        }
        Command::Move { id, ticks } => {
            if !(0..=4095).contains(ticks) {
                return Err(format!("{ticks} is outside 0..4095"));
            }
            if servo(chain, *id)?.turn_by_hand(*ticks) {
                Ok(format!("servo {id} turned by hand to {ticks}"))
            } else {
                Err(format!("servo {id} has torque on and holds its position"))
            }
        }
        Command::Fault { id, fault } => {
            let s = servo(chain, *id)?;
            s.inject(*fault);
            Ok(format!(
                "servo {id}: {fault:?}, hardware error 0x{:02X}, torque {}",
                s.hardware_error(),
                if s.torque_on() { "on" } else { "off" }
            ))
        }
        Command::Drop { id, .. }
        | Command::Corrupt { id, .. }
        | Command::Delay { id, .. }
        | Command::Absent { id, .. } => Ok(reply_faults(servo(chain, *id)?, cmd)),
        Command::Obstruct { id, ticks } => {
            if !(0..=4095).contains(ticks) {
                return Err(format!("{ticks} is outside 0..4095"));
            }
            servo(chain, *id)?.obstruct(*ticks);
            Ok(format!(
                "servo {id}: an object in the way at {ticks}; a move into it stops there, its current at the limit"
            ))
        }
        Command::Clear { id } => {
            servo(chain, *id)?.clear_obstruction();
            Ok(format!("servo {id}: the way is clear"))
        }
        Command::Firmware { id, version } => {
            servo(chain, *id)?.set_firmware(*version);
            Ok(format!(
                "servo {id} reports firmware {version}{}",
                if *version < crate::chain::FAST_SYNC_READ_FIRMWARE {
                    " (no Fast Sync Read)"
                } else {
                    ""
                }
            ))
        }
        Command::Detach { id } => chain
            .detach(*id)
            .map(|_| format!("servo {id} unplugged"))
            .ok_or_else(|| format!("no servo with id {id} on the bus")),
        Command::Attach {
            model,
            id,
            baud,
            ticks,
        } => {
            if crate::table::baud_index(*baud).is_none() {
                return Err(format!("{baud} is not an X-series baud rate"));
            }
            chain.attach(Servo::new(*model, *id, *baud, *ticks));
            Ok(format!(
                "{} plugged in as id {id} at {baud} baud",
                model.name
            ))
        }
        Command::Count => Ok(format!("{} packets received", chain.packets_received())),
        Command::Trace(_) | Command::Help | Command::Quit => Ok(String::new()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::table::XM430_W350;

    #[test]
    fn parses_and_applies() {
        let mut chain = Chain::new();
        chain.attach(Servo::new(XM430_W350, 4, 1_000_000, 2048));
        let run = |chain: &mut Chain, line: &str| -> Result<String, String> {
            let cmd = parse(line)?.ok_or("empty")?;
            apply(chain, &cmd)
        };
        assert!(run(&mut chain, "move 4 1000").is_ok());
        assert_eq!(chain.servo(4).map(|s| s.present_position()), Some(1000));
        assert!(run(&mut chain, "fault 4 overload")
            .unwrap_or_default()
            .contains("0x20"));
        assert!(run(&mut chain, "move 9 10")
            .unwrap_err()
            .contains("no servo with id 9"));
        assert!(run(&mut chain, "frob")
            .unwrap_err()
            .contains("unknown command"));
        assert!(run(&mut chain, "move 4")
            .unwrap_err()
            .contains("missing tick count"));
        assert!(run(&mut chain, "move 4 10 11")
            .unwrap_err()
            .contains("unexpected `11`"));
        assert!(run(&mut chain, "factory XL430-W250").is_ok());
        assert_eq!(chain.servo(1).map(|s| s.baud()), Some(57_600));
        assert_eq!(parse("  # comment"), Ok(None));
        // A ping of id 1 (the e-Manual's packet), then a frame with a bad CRC.
        let ping = [0xFF, 0xFF, 0xFD, 0x00, 0x01, 0x03, 0x00, 0x01, 0x19, 0x4E];
        assert_eq!(run(&mut chain, "count"), Ok("0 packets received".into()));
        chain.receive(&ping, 1_000_000);
        chain.receive(
            &[0xFF, 0xFF, 0xFD, 0x00, 0x01, 0x03, 0x00, 0x01, 0, 0],
            1_000_000,
        );
        assert_eq!(run(&mut chain, "count"), Ok("1 packets received".into()));
    }

    #[test]
    fn a_hand_moves_a_limp_servo_along_a_path() {
        let mut chain = Chain::new();
        chain.attach(Servo::new(XM430_W350, 4, 1_000_000, 2048));
        chain.attach(Servo::new(XM430_W350, 5, 1_000_000, 2048));
        let run = |chain: &mut Chain, line: &str| -> Result<String, String> {
            let cmd = parse(line)?.ok_or("empty")?;
            apply(chain, &cmd)
        };
        let position = |chain: &Chain, id: u8| chain.servo(id).map(|s| s.present_position());
        assert!(run(&mut chain, "path 4 2148 1948 over 200").is_ok());
        chain.advance(Duration::from_millis(50));
        assert_eq!(position(&chain, 4), Some(2098));
        chain.advance(Duration::from_millis(50));
        assert_eq!(position(&chain, 4), Some(2148));
        chain.advance(Duration::from_millis(100));
        assert_eq!(position(&chain, 4), Some(1948));
        chain.advance(Duration::from_millis(500));
        assert_eq!(
            position(&chain, 4),
            Some(1948),
            "the hand stops at its last point"
        );
        assert!(run(&mut chain, "path 4 over 100")
            .unwrap_err()
            .contains("no positions"));
        assert!(run(&mut chain, "path 4 100 200")
            .unwrap_err()
            .contains("over MS"));
        assert!(run(&mut chain, "path 4 5000 over 100")
            .unwrap_err()
            .contains("outside"));

        let poses =
            timed_poses("# t id:ticks\n100 4:2000 5:2100\n300 4:2048\n").unwrap_or_default();
        assert_eq!(poses.len(), 2);
        assert!(follow_paths(&mut chain, &poses).is_ok());
        chain.advance(Duration::from_millis(100));
        assert_eq!(
            (position(&chain, 4), position(&chain, 5)),
            (Some(2000), Some(2100))
        );
        chain.advance(Duration::from_millis(200));
        assert_eq!(position(&chain, 4), Some(2048));
        assert!(timed_poses("100 4:10\n50 4:20")
            .unwrap_err()
            .contains("line 2"));
        assert!(timed_poses("100 4-10").unwrap_err().contains("ID:TICKS"));
        // A servo with torque on holds: no path is started for any.
        if let Some(s) = chain.servo_mut(5) {
            s.poke(s.model().layout.torque_enable, 1);
        }
        assert!(run(&mut chain, "path 5 100 over 10")
            .unwrap_err()
            .contains("torque on"));
    }
}
