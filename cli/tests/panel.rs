//! `armctl panel` in a real browser: Debian's headless Chromium driven over
//! WebDriver (Selenium, in the tests' own Python environment, through
//! chromedriver), against `armctl panel --dry-run` and against `armctl
//! sim`'s pty, whose servos are watched through the simulator itself. Where
//! Chromium is not installed these tests say so and pass without a browser
//! (`.ci/run` installs it, so CI always runs them).

mod common;

use common::SimProcess;
use serde_json::{json, Value};
use std::io::{BufRead, BufReader, Write};
use std::path::{Path, PathBuf};
use std::process::{Child, ChildStdin, ChildStdout};
use std::time::{Duration, Instant};

const CHROMIUM: &str = "/usr/bin/chromium";
const CHROMEDRIVER: &str = "/usr/bin/chromedriver";

/// One browser at a time: several Chromiums at once on two cores starve
/// the panels they test.
static ONE_AT_A_TIME: std::sync::Mutex<()> = std::sync::Mutex::new(());

/// The browser. Where it is not installed the tests are compiled ignored
/// (`cli/build.rs`), so one run here asked for them all the same.
fn browser() -> Browser {
    assert!(
        Path::new(CHROMIUM).exists() && Path::new(CHROMEDRIVER).exists(),
        "the panel's browser tests need Debian's chromium and chromium-driver \
         ({CHROMIUM}, {CHROMEDRIVER}), which are not installed: sudo apt install chromium chromium-driver"
    );
    let turn = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let mut child = std::process::Command::new(common::python::python3())
        .arg(common::repo().join("tests/peers/browser.py"))
        .stdin(std::process::Stdio::piped())
        .stdout(std::process::Stdio::piped())
        .spawn()
        .unwrap_or_else(|e| panic!("{e}"));
    let stdin = child.stdin.take().unwrap_or_else(|| panic!("no stdin"));
    let stdout = BufReader::new(child.stdout.take().unwrap_or_else(|| panic!("no stdout")));
    Browser {
        child,
        stdin,
        stdout,
        _turn: turn,
    }
}

struct Browser {
    /// Held while the browser lives (see `ONE_AT_A_TIME`).
    _turn: std::sync::MutexGuard<'static, ()>,
    child: Child,
    stdin: ChildStdin,
    stdout: BufReader<ChildStdout>,
}

impl Browser {
    fn call(&mut self, order: Value) -> Value {
        writeln!(self.stdin, "{order}").unwrap_or_else(|e| panic!("{e}"));
        let mut line = String::new();
        self.stdout
            .read_line(&mut line)
            .unwrap_or_else(|e| panic!("{e}"));
        let answer: Value = serde_json::from_str(&line)
            .unwrap_or_else(|e| panic!("the browser said {line:?}: {e}"));
        assert_eq!(answer["ok"], true, "{order}: {answer}");
        answer["result"].clone()
    }

    fn open(&mut self, tab: &str, url: &str) {
        self.call(json!({"op": "open", "tab": tab, "url": url}));
    }

    fn js(&mut self, tab: &str, script: &str) -> Value {
        self.call(json!({"op": "js", "tab": tab, "script": script}))
    }

    /// Polls `script` (a JS expression) until it is truthy; its value.
    fn wait(&mut self, tab: &str, what: &str, expression: &str) -> Value {
        let deadline = Instant::now() + Duration::from_secs(20);
        loop {
            let v = self.js(tab, &format!("return {expression};"));
            if !(v.is_null() || v == false || v == 0 || v == "") {
                return v;
            }
            if Instant::now() >= deadline {
                let seen = self.js(
                    tab,
                    "return [document.getElementById('said').textContent, JSON.stringify(state && state.angles_deg), state && state.moving, state && state.fault, JSON.stringify(state && state.calibration)];",
                );
                panic!("waited 20 s for {what}; the page shows {seen}");
            }
            std::thread::sleep(Duration::from_millis(50));
        }
    }

    fn click(&mut self, tab: &str, css: &str) {
        self.call(json!({"op": "click", "tab": tab, "css": css}));
    }

    fn errors(&mut self, tab: &str) -> Vec<Value> {
        self.call(json!({"op": "errors", "tab": tab}))
            .as_array()
            .cloned()
            .unwrap_or_default()
    }
}

impl Drop for Browser {
    fn drop(&mut self) {
        let _ = writeln!(self.stdin, "{}", json!({"op": "quit"}));
        let _ = self.child.wait();
    }
}

/// A running `armctl panel`, and the address it printed.
struct Panel {
    child: Child,
    url: String,
    /// The same page without the token.
    bare: String,
}

/// `armctl ARGS --json panel --listen 127.0.0.1:0 PANEL_ARGS`.
fn panel_with(args: &[&str], panel_args: &[&str], dir: &Path) -> Panel {
    let mut all: Vec<&str> = args.to_vec();
    all.extend(["--json", "panel", "--listen", "127.0.0.1:0"]);
    all.extend_from_slice(panel_args);
    let mut child = common::spawn_remembering(&all, dir);
    let mut out = BufReader::new(child.stdout.take().unwrap_or_else(|| panic!("no stdout")));
    let mut line = String::new();
    out.read_line(&mut line).unwrap_or_else(|e| panic!("{e}"));
    let said: Value = serde_json::from_str(&line).unwrap_or_else(|e| {
        panic!(
            "armctl panel said {line:?} ({e}): {}",
            common::stderr_of(&mut child)
        )
    });
    let url = said["url"].as_str().unwrap_or_default().to_string();
    let bare = url.split('?').next().unwrap_or_default().to_string();
    Panel { child, url, bare }
}

fn panel(args: &[&str], dir: &Path) -> Panel {
    panel_with(args, &[], dir)
}

impl Drop for Panel {
    fn drop(&mut self) {
        common::kill("-INT", self.child.id());
        let _ = self.child.wait();
    }
}

fn tmp(name: &str) -> PathBuf {
    common::scratch("panel", name)
}

/// The page's tool position and the distance to `target`, metres.
fn distance_to(b: &mut Browser, tab: &str, target: &Value) -> f64 {
    let d = b.js(
        tab,
        &format!(
            "const t = {target}; const p = state.tool.position; \
             return Math.hypot(p[0] - t[0], p[1] - t[1], p[2] - t[2]);"
        ),
    );
    d.as_f64().unwrap_or(f64::NAN)
}

/// Waits until `tab` has the panel's state of `seconds` of its cycles after
/// the one it shows now (the state's own clock, `t_s`): what the loop did
/// meanwhile is in it, however loaded the machine.
fn later(b: &mut Browser, tab: &str, seconds: f64) {
    let now = b.js(tab, "return state.t_s;").as_f64().unwrap_or(0.0);
    b.wait(
        tab,
        "later states",
        &format!("state.t_s >= {}", now + seconds),
    );
}

#[test]
#[cfg_attr(
    browser_absent,
    ignore = "needs Debian's chromium and chromium-driver (/usr/bin/chromium, /usr/bin/chromedriver): sudo apt install chromium chromium-driver"
)]
fn the_page_shows_every_shipped_arm_with_no_console_errors() {
    let mut b = browser();
    let dir = tmp("arms");
    let configs = [
        // The config, its table's rows, its family, the servos on its bus
        // (the Interbotix arms' shadows too).
        ("config/arm.toml", 7, "dynamixel", 7),
        ("config/so101.toml", 6, "feetech", 6),
        ("config/so100.toml", 6, "feetech", 6),
        ("config/wx250s.toml", 7, "dynamixel", 9),
        ("config/vx300s.toml", 7, "dynamixel", 9),
        ("config/open_manipulator_x.toml", 5, "dynamixel", 5),
    ];
    for (i, (config, servos, family, on_bus)) in configs.iter().enumerate() {
        let p = panel(&["-c", config, "--dry-run"], &dir.join(format!("{i}")));
        // One tab, each arm's page in turn.
        let tab = "t".to_string();
        b.open(&tab, &p.url);
        b.wait(&tab, "the state", "state !== null && hello !== null");
        let rows = b.wait(
            &tab,
            "the servo table",
            "document.querySelectorAll('#servos tbody tr').length",
        );
        assert_eq!(rows, *servos, "{config}");
        let listed = b.js(&tab, "return hello.servos.map(s => s.family + ' ' + s.id);");
        assert!(listed.to_string().contains(family), "{config}: {listed}");
        // Every row filled in from the live read.
        let empty = b.js(
            &tab,
            "return [...document.querySelectorAll('#servos td.pos')].filter(td => td.textContent === '').length;",
        );
        assert_eq!(empty, 0, "{config}");
        assert_eq!(
            b.js(
                &tab,
                "return document.getElementById('control').textContent;"
            ),
            "you control the arm"
        );
        // A scan of the bus finds every servo, each one the config's.
        b.click(&tab, "#scan");
        let scanned = b.wait(
            &tab,
            "the scan",
            "document.getElementById('scan-table').rows.length > 1 && [...document.getElementById('scan-table').rows].slice(1).map(r => r.cells[3].textContent)",
        );
        let roles = scanned.as_array().cloned().unwrap_or_default();
        assert_eq!(roles.len(), *on_bus, "{config}: {scanned}");
        assert!(
            roles.iter().all(|r| r != "not in the config"),
            "{config}: {scanned}"
        );
        let jogs = b.js(
            &tab,
            "return document.querySelectorAll('#jog input').length;",
        );
        assert_eq!(jogs, b.js(&tab, "return hello.dofs.length;"), "{config}");
        if i == 0 {
            // The picture in the README: a target previewed on the desk arm.
            b.call(json!({"op": "click_at", "tab": tab, "css": "#view-side", "dx": 40, "dy": -60}));
            b.wait(&tab, "a preview", "preview !== null");
            // Drawn: two animation frames after the preview came.
            b.js(&tab, "window.painted = false; requestAnimationFrame(() => requestAnimationFrame(() => { window.painted = true; })); return 0;");
            b.wait(&tab, "the preview drawn", "window.painted");
            let shot = common::repo().join("target/panel.png");
            b.call(json!({"op": "screenshot", "tab": tab, "path": shot}));
            let docs = common::repo().join("docs/img/panel.png");
            let _ = std::fs::copy(&shot, docs);
        }
        let errors = b.errors(&tab);
        assert!(errors.is_empty(), "{config}: {errors:?}");
    }
}

#[test]
#[cfg_attr(
    browser_absent,
    ignore = "needs Debian's chromium and chromium-driver (/usr/bin/chromium, /usr/bin/chromedriver): sudo apt install chromium chromium-driver"
)]
fn a_slider_a_target_and_stop_reach_the_wire() {
    let mut b = browser();
    let dir = tmp("wire");
    let mut sim = SimProcess::spawn_remembering(&["--reset"], &dir.join("sim"));
    let p = panel(&["--port", &sim.device], &dir);
    b.open("a", &p.url);
    b.wait("a", "the state", "state !== null && hello !== null");
    let id = b
        .js(
            "a",
            "return hello.servos.find(s => s.dof === 'elbow_flex').id;",
        )
        .as_u64()
        .unwrap_or(0) as u8;
    let idx = usize::from(id) - 1;

    // A slider to its end: the Goal Position on the wire is the limit's.
    let max = b.js(
        "a",
        "const d = hello.dofs.find(d => d.name === 'elbow_flex'); const i = document.getElementById('jog-elbow_flex'); \
         i.value = d.max_deg; i.dispatchEvent(new Event('change')); return d.max_deg;",
    );
    let max = max.as_f64().unwrap_or(f64::NAN);
    b.wait(
        "a",
        "the elbow at its limit",
        &format!("!state.moving && Math.abs(state.angles_deg.elbow_flex - {max}) < 0.3"),
    );
    let at_limit = sim.list(7)[idx];
    // Beyond the limit (a page that sends what no slider can): refused,
    // said so, and the Goal Position on the wire stays the limit's.
    b.js(
        "a",
        &format!(
            "send({{cmd: 'jog', dof: 'elbow_flex', deg: {}}}); return 0;",
            max + 30.0
        ),
    );
    let said = b.wait(
        "a",
        "the refusal said",
        "document.getElementById('said').textContent.includes('outside its limits') && document.getElementById('said').textContent",
    );
    // Time for a goal, had one been sent, to show: some 15 cycles.
    sim.wait_packets(15);
    let after = sim.list(7)[idx];
    assert_eq!(after.goal_ticks, at_limit.goal_ticks, "{said}");
    sim.assert_still(&[]);

    // Back to the elbow's home angle, away from its limit.
    b.js(
        "a",
        "send({cmd: 'jog', dof: 'elbow_flex', deg: 90}); return 0;",
    );
    b.wait(
        "a",
        "the elbow home",
        "!state.moving && Math.abs(state.angles_deg.elbow_flex - 90) < 0.3",
    );

    // A click in a view, its preview, then there: within 1 mm.
    let centre = b.js(
        "a",
        "const c = document.getElementById('view-side'); const q = project('side', c, state.tool.position); \
         return [q[0] - c.width / 2, q[1] - c.height / 2];",
    );
    let (dx, dy) = (
        centre[0].as_f64().unwrap_or(0.0) - 25.0,
        centre[1].as_f64().unwrap_or(0.0) + 20.0,
    );
    b.call(json!({"op": "click_at", "tab": "a", "css": "#view-side", "dx": dx as i64, "dy": dy as i64}));
    let preview = b.wait("a", "a preview", "preview");
    assert_eq!(preview["reached"], true, "{preview}");
    let target = preview["target"].clone();
    b.click("a", "#target-go");
    b.wait(
        "a",
        "the arm at the target",
        &format!(
            "!state.moving && Math.hypot(...state.tool.position.map((v, i) => v - {target}[i])) < 0.001"
        ),
    );
    let d = distance_to(&mut b, "a", &target);
    assert!(d < 0.001, "{d} m from the target");

    // A nudge up: the tool 10 mm higher, its orientation kept (the desk
    // arm has seven DOFs); then a turn about z, its position kept.
    assert_eq!(b.js("a", "return hello.orientation;"), "full");
    let before = b.js("a", "return [state.tool.position, state.tool.axes];");
    b.click("a", "#nudge button[data-axis='2'][data-sign='1']");
    let said = b.wait(
        "a",
        "the nudge said",
        "document.getElementById('said').textContent.startsWith('nudged') && document.getElementById('said').textContent",
    );
    b.wait(
        "a",
        "the tool 10 mm up",
        &format!(
            "!state.moving && Math.abs(state.tool.position[2] - {} - 0.01) < 0.001",
            before[0][2]
        ),
    );
    let after = b.js("a", "return [state.tool.position, state.tool.axes];");
    for axis in 0..3 {
        let dot: f64 = (0..3)
            .map(|i| {
                before[1][axis][i].as_f64().unwrap_or(0.0)
                    * after[1][axis][i].as_f64().unwrap_or(0.0)
            })
            .sum();
        assert!(
            dot > 1f64.to_radians().cos(),
            "axis {axis} turned ({said}): {before} {after}"
        );
    }
    b.js(
        "a",
        "document.getElementById('said').textContent = ''; return 0;",
    );
    b.click("a", "#turn button[data-axis='2'][data-sign='1']");
    b.wait(
        "a",
        "the turn said",
        "document.getElementById('said').textContent.startsWith('nudged')",
    );
    // Under way (states of 0.1 s of the panel's cycles since), then at rest.
    later(&mut b, "a", 0.1);
    b.wait("a", "the turn done", "!state.moving");
    let turned = b.js("a", "return [state.tool.position, state.tool.axes];");
    let moved_m: f64 = (0..3)
        .map(|i| {
            (turned[0][i].as_f64().unwrap_or(0.0) - after[0][i].as_f64().unwrap_or(0.0)).powi(2)
        })
        .sum::<f64>()
        .sqrt();
    let said = b.js("a", "return document.getElementById('said').textContent;");
    assert!(
        moved_m < 0.001,
        "the turn moved the tool {moved_m} m ({said})"
    );

    // A long move, and STOP: the arm decelerates to rest short of it.
    for stop in ["button", "space"] {
        let far = b.js(
            "a",
            "const p = state.tool.position; const a = 2.4; \
             const t = [p[0] * Math.cos(a) - p[1] * Math.sin(a), p[0] * Math.sin(a) + p[1] * Math.cos(a), p[2]]; \
             send({cmd: 'reach', target: t}); return t;",
        );
        sim.wait_for_motion();
        match stop {
            "button" => b.click("a", "#stop"),
            _ => {
                b.js("a", "document.activeElement.blur(); return 0;");
                b.call(json!({"op": "key", "tab": "a", "key": "SPACE"}));
            }
        }
        sim.assert_still(&[]);
        let d = distance_to(&mut b, "a", &far);
        assert!(d > 0.005, "{stop}: the arm went on to the target ({d} m)");
        b.wait(
            "a",
            "the stop said",
            "document.getElementById('said').textContent.startsWith('stop')",
        );
    }
    assert!(b.errors("a").is_empty());
}

#[test]
#[cfg_attr(
    browser_absent,
    ignore = "needs Debian's chromium and chromium-driver (/usr/bin/chromium, /usr/bin/chromedriver): sudo apt install chromium chromium-driver"
)]
fn control_needs_the_token_and_one_page_holds_it() {
    let mut b = browser();
    let dir = tmp("control");
    let p = panel(&["--dry-run"], &dir);
    b.open("owner", &p.url);
    b.wait("owner", "the state", "state !== null");
    b.open("second", &p.url);
    b.open("stranger", &p.bare);
    for tab in ["second", "stranger"] {
        b.wait(tab, "the state", "state !== null");
    }
    assert_eq!(
        b.js(
            "second",
            "return document.getElementById('control').textContent;"
        ),
        "watching: another page controls the arm"
    );
    assert_eq!(
        b.js(
            "stranger",
            "return document.getElementById('control').textContent;"
        ),
        "watching: control needs the token the panel printed"
    );
    // Their sliders are off; an order sent anyway is refused, nothing moves.
    assert_eq!(
        b.js(
            "stranger",
            "return document.getElementById('jog-elbow_flex').disabled;"
        ),
        true
    );
    let before = b.js("owner", "return state.angles_deg.elbow_flex;");
    for tab in ["second", "stranger"] {
        b.js(
            tab,
            "send({cmd: 'jog', dof: 'elbow_flex', deg: 40}); send({cmd: 'torque', id: 3, on: false}); return 0;",
        );
        b.wait(
            tab,
            "the refusal",
            "document.getElementById('said').textContent.includes('this page watches')",
        );
    }
    // Time for a move, had one been sent, to show.
    later(&mut b, "owner", 0.4);
    let after = b.js("owner", "return state.angles_deg.elbow_flex;");
    assert!(
        (before.as_f64().unwrap_or(0.0) - after.as_f64().unwrap_or(1.0)).abs() < 0.05,
        "{before} {after}"
    );
    // A STOP is anyone's.
    b.js("stranger", "stop(); return 0;");
    b.wait(
        "stranger",
        "the stop said",
        "document.getElementById('said').textContent.startsWith('stop')",
    );
}

#[test]
#[cfg_attr(
    browser_absent,
    ignore = "needs Debian's chromium and chromium-driver (/usr/bin/chromium, /usr/bin/chromedriver): sudo apt install chromium chromium-driver"
)]
fn closing_the_controlling_tab_stops_a_move() {
    let mut b = browser();
    let dir = tmp("close");
    let mut sim = SimProcess::spawn_remembering(&["--reset"], &dir.join("sim"));
    let p = panel(&["--port", &sim.device], &dir);
    b.open("watcher", &p.bare);
    b.open("owner", &p.url);
    b.wait("owner", "the state", "state !== null");
    let far = b.js(
        "owner",
        "const p = state.tool.position; const a = 1.2; \
             const t = [p[0] * Math.cos(a) - p[1] * Math.sin(a), p[0] * Math.sin(a) + p[1] * Math.cos(a), p[2]]; \
             send({cmd: 'reach', target: t}); return t;",
    );
    sim.wait_for_motion();
    // Well under way: some cycles of the panel later.
    sim.wait_packets(8);
    b.call(json!({"op": "close", "tab": "owner"}));
    sim.assert_still(&[]);
    b.wait(
        "watcher",
        "the arm at rest",
        "state && !state.moving && !state.controlled",
    );
    let d = distance_to(&mut b, "watcher", &far);
    assert!(d > 0.005, "the arm went on to the target ({d} m)");
}

#[test]
#[cfg_attr(
    browser_absent,
    ignore = "needs Debian's chromium and chromium-driver (/usr/bin/chromium, /usr/bin/chromedriver): sudo apt install chromium chromium-driver"
)]
fn a_servo_fault_shows_on_the_page_with_the_servo_named() {
    let mut b = browser();
    let dir = tmp("fault");
    let mut sim = SimProcess::spawn_remembering(&["--reset"], &dir.join("sim"));
    let p = panel(&["--port", &sim.device], &dir);
    b.open("a", &p.url);
    b.wait("a", "the state", "state !== null");
    sim.say("fault 2 overload");
    let shown = b.wait(
        "a",
        "the fault shown",
        "!document.getElementById('fault').hidden && document.getElementById('fault').textContent",
    );
    assert!(shown.to_string().contains("servo 2"), "{shown}");
    let row = b.wait(
        "a",
        "servo 2's row",
        "document.querySelector('#servo-2 .err').textContent",
    );
    assert!(row.to_string().to_lowercase().contains("overload"), "{row}");
    assert_eq!(
        b.js(
            "a",
            "return !document.querySelector('#servo-2 .clear-fault').hidden;"
        ),
        true
    );
    // Rebooted from the page: the error gone, the servo limp; its torque
    // button holds it again.
    b.click("a", "#servo-2 .clear-fault");
    b.wait(
        "a",
        "the fault cleared",
        "document.getElementById('fault').hidden && document.querySelector('#servo-2 .torque').textContent === 'off'",
    );
    let rebooted = sim.list(7)[1];
    assert_eq!(
        (rebooted.hardware_error, rebooted.torque_on),
        (0, false),
        "{rebooted:?}"
    );
    b.click("a", "#servo-2 .torque");
    b.wait(
        "a",
        "servo 2 holding",
        "document.querySelector('#servo-2 .torque').textContent === 'on'",
    );
    assert!(sim.list(7)[1].torque_on);

    // An SO-101: the STS3215 has no reboot; the same button clears its
    // error the family's way (torque on again), and the servo holds again.
    let mut so101 = SimProcess::spawn_remembering(
        &["-c", "config/so101.toml", "--reset"],
        &dir.join("so101-sim"),
    );
    so101.servos = 6;
    let p = panel(
        &["-c", "config/so101.toml", "--port", &so101.device],
        &dir.join("so101"),
    );
    b.open("s", &p.url);
    b.wait("s", "the state", "state !== null");
    so101.say("fault 3 overload");
    b.wait(
        "s",
        "the fault shown",
        "!document.getElementById('fault').hidden && !document.querySelector('#servo-3 .clear-fault').hidden",
    );
    b.click("s", "#servo-3 .clear-fault");
    b.wait(
        "s",
        "the fault cleared",
        "document.getElementById('fault').hidden && document.querySelector('#servo-3 .torque').textContent === 'off'",
    );
    let cleared = so101.list(6)[2];
    assert_eq!(cleared.hardware_error, 0, "{cleared:?}");
    b.click("s", "#servo-3 .torque");
    b.wait(
        "s",
        "servo 3 holding",
        "document.querySelector('#servo-3 .torque').textContent === 'on'",
    );
    assert!(so101.list(6)[2].torque_on);
    sim.assert_still(&[]);
}

#[test]
#[cfg_attr(
    browser_absent,
    ignore = "needs Debian's chromium and chromium-driver (/usr/bin/chromium, /usr/bin/chromedriver): sudo apt install chromium chromium-driver"
)]
fn a_recording_made_on_the_page_replays_from_it() {
    let mut b = browser();
    let dir = tmp("takes");
    let mut sim = SimProcess::spawn_remembering(&["--reset"], &dir.join("sim"));
    let folder = dir.join("takes");
    std::fs::create_dir_all(&folder).unwrap_or_else(|e| panic!("{e}"));
    let folder_arg = folder.display().to_string();
    let p = panel_with(
        &["--port", &sim.device],
        &["--recordings", &folder_arg],
        &dir,
    );
    b.open("a", &p.url);
    b.wait("a", "the state", "state !== null");
    let jog_to = |b: &mut Browser, deg: f64| {
        b.js(
            "a",
            &format!("send({{cmd: 'jog', dof: 'elbow_flex', deg: {deg}}}); return 0;"),
        );
        b.wait(
            "a",
            "the elbow there",
            &format!("!state.moving && Math.abs(state.angles_deg.elbow_flex - {deg}) < 0.3"),
        );
    };
    // A name that is a path is refused: nothing is written outside.
    b.js(
        "a",
        "document.getElementById('take-name').value = '../out.mcap'; return 0;",
    );
    b.click("a", "#record");
    b.wait(
        "a",
        "the refusal",
        "document.getElementById('said').textContent.includes('not a recording')",
    );
    assert!(!dir.join("out.mcap").exists());
    b.js(
        "a",
        "document.getElementById('take-name').value = 'wave.mcap'; return 0;",
    );
    b.click("a", "#record");
    b.wait(
        "a",
        "the recording under way",
        "document.getElementById('take-status').textContent.includes('wave.mcap')",
    );
    jog_to(&mut b, 40.0);
    jog_to(&mut b, 10.0);
    b.click("a", "#record-stop");
    b.wait(
        "a",
        "the recording ended",
        "document.getElementById('said').textContent.startsWith('recorded')",
    );
    let bytes = std::fs::read(folder.join("wave.mcap")).unwrap_or_default();
    let read = armctl_ros2::bag::read_joint_states(&bytes).unwrap_or_else(|e| panic!("{e}"));
    let states = read.on("/joint_states");
    assert!(states.len() > 50, "{} frames", states.len());
    let column = states[0]
        .state
        .name
        .iter()
        .position(|n| n == "elbow_flex")
        .unwrap_or(usize::MAX);
    let elbow: Vec<f64> = states
        .iter()
        .map(|s| s.state.position[column].to_degrees())
        .collect();
    // From home (90°) to 40°, then 10°: both recorded.
    assert!(elbow.iter().any(|v| (v - 40.0).abs() < 0.5), "{elbow:?}");
    let last = elbow.last().copied().unwrap_or(f64::NAN);
    assert!((last - 10.0).abs() < 0.5, "{last}");
    // Elsewhere, then the take replayed from the page: it ends where the
    // recording did.
    jog_to(&mut b, 120.0);
    b.wait(
        "a",
        "the file listed",
        "[...document.getElementById('take-files').options].some(o => o.value === 'wave.mcap')",
    );
    b.js(
        "a",
        "document.getElementById('take-files').value = 'wave.mcap'; return 0;",
    );
    b.click("a", "#replay");
    b.wait(
        "a",
        "the replay done",
        "(state.notice || '').startsWith('replayed wave.mcap') && !state.moving",
    );
    let end = b.js("a", "return state.angles_deg.elbow_flex;");
    assert!(
        (end.as_f64().unwrap_or(f64::NAN) - last).abs() < 0.3,
        "{end} vs {last}"
    );
    sim.assert_still(&[]);
}

#[test]
#[cfg_attr(
    browser_absent,
    ignore = "needs Debian's chromium and chromium-driver (/usr/bin/chromium, /usr/bin/chromedriver): sudo apt install chromium chromium-driver"
)]
fn calibration_is_a_guided_page_that_shows_what_it_writes_first() {
    let mut b = browser();
    let dir = tmp("calibrate");
    // A config of its own: its calibration file is written beside it.
    let config = dir.join("arm.toml");
    std::fs::copy(common::repo().join("config/arm.toml"), &config)
        .unwrap_or_else(|e| panic!("{e}"));
    let calibration = dir.join("arm.calibration.toml");
    let mut sim = SimProcess::spawn_remembering(&["--reset"], &dir.join("sim"));
    let c = config.display().to_string();
    let p = panel(&["-c", &c, "--port", &sim.device], &dir);
    b.open("a", &p.url);
    b.wait("a", "the state", "state !== null");
    let said = |b: &mut Browser, starts: &str| {
        b.wait(
            "a",
            starts,
            &format!("document.getElementById('said').textContent.startsWith({starts:?})"),
        );
    };
    // The check: the elbow turned 5°, the page saying which way the tool
    // should go; "the other way" reverses it, shown and not yet written.
    let goal_before = sim.list(7)[3].goal_ticks;
    b.js(
        "a",
        "document.getElementById('calib-dof').value = 'elbow_flex'; return 0;",
    );
    b.click("a", "#calib-check");
    said(&mut b, "elbow_flex: turned +5°");
    b.wait(
        "a",
        "the turn done",
        "!state.moving && Math.abs(state.angles_deg.elbow_flex - 95) < 0.3",
    );
    assert_eq!(sim.list(7)[3].goal_ticks - goal_before, 57);
    b.click("a", "#calib-reverse");
    said(&mut b, "elbow_flex's direction reversed");
    let row = b.wait(
        "a",
        "the reversal shown",
        "document.getElementById('calib-table').rows.length > 1 && [...document.getElementById('calib-table').rows[1].cells].map(c => c.textContent)",
    );
    assert_eq!(row[2], "reversed", "{row}");
    assert!(!calibration.exists(), "written before Write");
    // Cancelled: nothing written; the arm still held.
    b.click("a", "#calib-cancel");
    said(&mut b, "the calibration is as it was");
    assert!(!calibration.exists());

    // Limp only once asked twice.
    b.click("a", "#calib-limp");
    assert!(sim.list(7).iter().all(|s| s.torque_on));
    b.click("a", "#calib-limp-yes");
    said(&mut b, "torque is off");
    assert!(sim.list(7).iter().all(|s| !s.torque_on));
    // The zero read with the elbow's servo turned 100 ticks by hand: shown
    // first, nothing written yet.
    // (`move` sets the servo there at once; the zero step reads the
    // servos when it is clicked.)
    sim.say("move 4 2148");
    b.click("a", "#calib-zero");
    let notes = b.wait(
        "a",
        "the zero shown",
        "document.getElementById('calib-notes').textContent",
    );
    assert!(
        notes.to_string().contains("arm.calibration.toml"),
        "{notes}"
    );
    let row = b.js(
        "a",
        "return [...document.querySelectorAll('#calib-table tr')].map(r => [...r.cells].map(c => c.textContent)).find(r => r[0] === 'elbow_flex');",
    );
    assert_eq!(row[2], "2148", "{row}");
    assert!(!calibration.exists(), "written before Write");
    b.click("a", "#calib-write");
    said(&mut b, "written to");
    let text = std::fs::read_to_string(&calibration).unwrap_or_default();
    assert!(text.contains("elbow_flex"), "{text}");
    // It drives no more until restarted.
    b.js(
        "a",
        "send({cmd: 'jog', dof: 'shoulder_yaw', deg: 5}); return 0;",
    );
    said(&mut b, "the calibration was written: restart the panel");
    // The range swept by hand, the live min and max on the page.
    b.click("a", "#calib-range");
    said(&mut b, "sweeping");
    let moving = sim.say("path 4 1900 1900 2500 2500 2148 over 1500");
    assert!(moving.contains("moving by hand"), "{moving}");
    b.wait(
        "a",
        "the sweep's max",
        "[...document.querySelectorAll('#calib-table tr')].some(r => r.cells[0].textContent === 'elbow_flex' && Number(r.cells[3].textContent) >= 2495 && Number(r.cells[2].textContent) <= 1905)",
    );
    // The hand's sweep ends back at the zero.
    common::wait_until("the sweep's end", Duration::from_secs(10), || {
        sim.list(7)[3].present_ticks == 2148
    });
    b.click("a", "#calib-range-done");
    said(&mut b, "the ranges measured");
    let before = std::fs::read_to_string(&calibration).unwrap_or_default();
    b.click("a", "#calib-write");
    said(&mut b, "written to");
    let after = std::fs::read_to_string(&calibration).unwrap_or_default();
    assert_ne!(before, after);
    // The range stored, and the zero written before kept with it.
    let elbow = after
        .split("[[servo]]")
        .find(|s| s.contains("dof = \"elbow_flex\""))
        .unwrap_or_default();
    for line in [
        "zero_offset_ticks = -924",
        "min_ticks = 1900",
        "max_ticks = 2500",
    ] {
        assert!(elbow.contains(line), "{line}: {elbow}");
    }
    assert!(b.errors("a").is_empty());
}

#[test]
#[cfg_attr(
    browser_absent,
    ignore = "needs Debian's chromium and chromium-driver (/usr/bin/chromium, /usr/bin/chromedriver): sudo apt install chromium chromium-driver"
)]
fn factory_new_servos_are_set_up_from_the_page_one_at_a_time() {
    let mut b = browser();
    let dir = tmp("setup");
    let mut sim = SimProcess::spawn_remembering(&["--factory"], &dir.join("sim"));
    let port = sim.device.clone();
    {
        let p = panel_with(
            &["--port", &port, "--baud", "57600,1000000"],
            &["--setup"],
            &dir,
        );
        b.open("a", &p.url);
        b.wait(
            "a",
            "the steps",
            "document.querySelectorAll('#setup-steps li').length",
        );
        assert_eq!(
            b.js("a", "return document.getElementById('views').hidden;"),
            true
        );
        let steps = [
            "shoulder_yaw",
            "shoulder_pitch",
            "shoulder_roll",
            "elbow_flex",
            "forearm_twist",
            "wrist_flex",
            "wrist_deviation",
        ];
        for (i, dof) in steps.iter().enumerate() {
            b.wait(
                "a",
                "the step",
                &format!("document.getElementById('setup-step').textContent.includes('servo for {dof} ')"),
            );
            assert!(sim.say("next").contains("plugged in a factory-new"));
            b.click("a", "#setup-next");
            let log = b.wait(
                "a",
                "the servo set up",
                &format!("document.getElementById('setup-log').textContent.split('\\n').length === {} && document.getElementById('setup-log').textContent", i + 1),
            );
            let last = log
                .as_str()
                .unwrap_or_default()
                .lines()
                .last()
                .unwrap_or_default()
                .to_string();
            assert!(
                last.starts_with(&format!("{dof}: found id 1 at 57600 baud"))
                    && last.contains(&format!("now id {} at 1000000 baud", i + 1)),
                "{last}"
            );
        }
        b.wait(
            "a",
            "the end",
            "document.getElementById('setup-step').textContent.startsWith('All 7 servos are set up')",
        );
        assert!(b.errors("a").is_empty());
    }
    // The arm answers as configured.
    let status = common::armctl(&["--port", &port, "status"], None);
    assert_eq!(common::code(&status), 0, "{}", common::stderr(&status));
}
