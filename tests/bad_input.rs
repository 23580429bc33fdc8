//! The table of `docs/bad-input.md` is the test: every row's command runs on the built binary
//! and must give the row's exit code and, when refused, exactly the row's message on stderr
//! (nothing on stdout); when answered, stdout must contain the row's fragment (a status or an
//! outcome). So the document cannot go stale.

use std::path::Path;
use std::process::Command;

/// One table row: the command (starting with `lipmpc`), the exit code, the message or fragment.
#[derive(Debug)]
struct Row {
    case: String,
    command: Vec<String>,
    exit: i32,
    expected: String,
}

/// Cells of a markdown table row, split at unescaped `|`, with `\|` unescaped and code spans
/// (`` `x` `` or ``` `` x `` ```) unwrapped.
fn cells(line: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut cur = String::new();
    let mut chars = line.trim().trim_start_matches('|').chars().peekable();
    while let Some(c) = chars.next() {
        match c {
            '\\' if chars.peek() == Some(&'|') => cur.push(chars.next().unwrap()),
            '|' => out.push(std::mem::take(&mut cur)),
            c => cur.push(c),
        }
    }
    out.iter()
        .map(|c| {
            let c = c.trim();
            let c = c.strip_prefix("`` ").and_then(|c| c.strip_suffix(" ``")).unwrap_or(c);
            c.strip_prefix('`').and_then(|c| c.strip_suffix('`')).unwrap_or(c).to_string()
        })
        .collect()
}

fn rows() -> Vec<Row> {
    let doc = std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/bad-input.md")).unwrap();
    doc.lines()
        .filter(|l| l.starts_with("| ") && !l.starts_with("| Case"))
        .map(|l| {
            let c = cells(l);
            assert_eq!(c.len(), 4, "a row needs case, command, exit, message: {l}");
            Row {
                case: c[0].clone(),
                command: c[1].split_whitespace().map(String::from).collect(),
                exit: c[2].parse().unwrap_or_else(|_| panic!("exit code of {l}")),
                expected: c[3].clone(),
            }
        })
        .collect()
}

#[test]
fn every_row_of_the_bad_input_table_holds() {
    let rows = rows();
    assert!(rows.len() >= 20, "only {} rows parsed", rows.len());
    let root = env!("CARGO_MANIFEST_DIR");
    let mut failures = Vec::new();
    for row in &rows {
        assert_eq!(row.command[0], "lipmpc", "{row:?}");
        if row.command[1] == "walk" && !cfg!(feature = "mujoco") {
            continue; // the subcommand exists only with MuJoCo
        }
        let out = Command::new(env!("CARGO_BIN_EXE_lipmpc")).args(&row.command[1..]).current_dir(root).output().unwrap();
        let (stdout, stderr) = (String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
        let code = out.status.code().unwrap_or(-1);
        let ok = if row.exit == 0 {
            code == 0 && stdout.contains(&row.expected)
        } else {
            code == row.exit && stderr.trim_end() == row.expected && stdout.is_empty()
        };
        if !ok {
            failures.push(format!("{}: exit {code}\n  stderr: {stderr}  stdout: {:.300}\n  expected: {}", row.case, stdout, row.expected));
        }
    }
    assert!(failures.is_empty(), "{} rows do not hold:\n{}", failures.len(), failures.join("\n"));
}

#[test]
fn table_cells_unescape_pipes_and_code_spans() {
    let c = cells(r"| far goal | `lipmpc solve x.json` | 2 | `goal[0]: \|1e117\| exceeds 1` |");
    assert_eq!(c, ["far goal", "lipmpc solve x.json", "2", "goal[0]: |1e117| exceeds 1"]);
    assert_eq!(cells("| a | `` say `hi` `` | 0 | b |")[1], "say `hi`");
}
