//! The docs against the tree: every path, config key and command that README.md, CHANGELOG.md
//! and docs/*.md cite must exist. A path (a code span or a link that starts with one of the
//! repository's top-level directories) must be a file or directory; a dotted key whose first
//! part is a config table or a `summary.json` field must be a key of the config schema
//! (probed: the key set in a preset that then fails only for its value, never as an unknown
//! field) or of a summary that a short run writes; `longwall <command>` (and `longwall bench
//! <what>`) must be a command the binary has. A planted bad reference of each kind fails.

mod common;

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

use common::*;

/// The top-level directories a cited path starts with.
const ROOTS: [&str; 9] = [
    "crates/",
    "services/",
    "deploy/",
    "docs/",
    "examples/",
    "scripts/",
    "tests/",
    ".ci/",
    "runs/",
];

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// One reference that does not resolve: the file, what it cites, and why.
#[derive(Debug, PartialEq)]
struct Broken {
    file: String,
    cited: String,
    why: &'static str,
}

/// The broken references one per line, for an assertion's message.
fn listing(broken: &[Broken]) -> String {
    broken
        .iter()
        .map(|b| format!("{}: `{}`: {}", b.file, b.cited, b.why))
        .collect::<Vec<_>>()
        .join("\n")
}

/// What the tree has: the config keys a probe accepts, the summary's keys, the commands.
struct Tree {
    presets: Vec<toml::Table>,
    config_roots: BTreeSet<String>,
    summary_keys: BTreeSet<String>,
    summary_roots: BTreeSet<String>,
    commands: BTreeSet<String>,
    bench: BTreeSet<String>,
}

/// The names a `--help` lists under "Commands:".
fn commands_of(args: &[&str]) -> BTreeSet<String> {
    let out = std::process::Command::new(LONGWALL)
        .args(args)
        .output()
        .expect("longwall --help");
    let text = String::from_utf8_lossy(&out.stdout).into_owned();
    text.lines()
        .skip_while(|l| !l.starts_with("Commands:"))
        .skip(1)
        .take_while(|l| l.starts_with("  "))
        .filter_map(|l| l.split_whitespace().next())
        .map(str::to_owned)
        .collect()
}

fn flatten(prefix: &str, v: &serde_json::Value, out: &mut BTreeSet<String>) {
    match v {
        serde_json::Value::Object(map) => {
            for (k, v) in map {
                let key = if prefix.is_empty() {
                    k.clone()
                } else {
                    format!("{prefix}.{k}")
                };
                out.insert(key.clone());
                flatten(&key, v, out);
            }
        }
        serde_json::Value::Array(items) => {
            for item in items {
                flatten(prefix, item, out);
            }
        }
        _ => {}
    }
}

impl Tree {
    fn load(scratch_dir: &Path, face: &str) -> Self {
        let presets: Vec<toml::Table> = scenario::presets::NAMES
            .iter()
            .map(|name| {
                let config = scenario::presets::by_name(name).expect("a preset");
                config.to_toml().parse().expect("a preset's TOML")
            })
            .collect();
        let config_roots = presets.iter().flat_map(|t| t.keys().cloned()).collect();
        // Summaries with every part a run can write: the full-scale face with a drag share, a
        // fault and its stall watch in `sim`; the runtime's own parts in `run`, in lockstep
        // and on the wall clock.
        let longwall = scenario::presets::NAMES
            .iter()
            .position(|n| *n == "longwall");
        let mut with_share = presets[longwall.expect("the longwall preset")].clone();
        if let Some(toml::Value::Table(conveyor)) = with_share.get_mut("conveyor") {
            conveyor.insert("drag_share_of_rating".into(), toml::Value::Float(0.2));
        }
        let config = scratch_dir.join("share.toml");
        std::fs::write(&config, toml::to_string(&with_share).expect("TOML")).expect("config");
        let config = config.to_str().expect("utf8").to_owned();
        let face = face.to_owned();
        let short = ["--supports", "3", "--duration", "0.5", "--quiet"];
        let runs: [(&str, Vec<&str>); 3] = [
            ("sim", vec!["sim", &config, "--fault", "stuck:1@0.2"]),
            ("run", vec!["run", &config, "--face", &face]),
            (
                "rt",
                vec!["run", &config, "--face", &face, "--mode", "realtime"],
            ),
        ];
        let mut summary_keys = BTreeSet::new();
        for (name, args) in runs {
            let out = scratch_dir.join(name);
            let mut args = args;
            args.extend(short);
            args.extend(["--out", out.to_str().expect("utf8")]);
            let (status, err) = run_to_end(&args, std::time::Duration::from_secs(120));
            assert!(status.success(), "{args:?} for its summary: {err}");
            flatten("", &summary(&out), &mut summary_keys);
        }
        assert_clean(&face);
        let summary_roots = summary_keys
            .iter()
            .filter(|k| !k.contains('.'))
            .cloned()
            .collect();
        Self {
            presets,
            config_roots,
            summary_keys,
            summary_roots,
            commands: commands_of(&["--help"]),
            bench: commands_of(&["bench", "--help"]),
        }
    }

    /// The key is in the schema: set to a value no field takes, some preset refuses it for
    /// its value (or takes it: a free table), and none says it is an unknown field.
    fn config_has(&self, key: &str) -> bool {
        let parts: Vec<&str> = key.split('.').collect();
        self.presets.iter().any(|preset| {
            let mut table = preset.clone();
            let mut at = &mut table;
            for part in &parts[..parts.len() - 1] {
                let next = at
                    .entry(part.to_string())
                    .or_insert_with(|| toml::Value::Table(toml::Table::new()));
                match next {
                    toml::Value::Table(t) => at = t,
                    _ => return false,
                }
            }
            let leaf = parts[parts.len() - 1].to_string();
            if !at.contains_key(&leaf) {
                at.insert(
                    leaf,
                    toml::Value::Datetime("1979-05-27".parse().expect("a date")),
                );
            }
            match scenario::Config::from_toml(&toml::to_string(&table).expect("TOML")) {
                Ok(_) => true,
                // A table refuses the probe as a struct does: "unknown field
                // `$__toml_private_datetime`"; an unknown key names itself.
                Err(e) => {
                    let e = e.to_string();
                    !e.contains("unknown field") || e.contains("unknown field `$__toml_private")
                }
            }
        })
    }

    fn summary_has(&self, key: &str) -> bool {
        self.summary_keys.contains(key)
    }
}

/// The code spans of a markdown text (inline and fenced), and its link targets.
fn citations(text: &str) -> (Vec<String>, Vec<String>) {
    let mut spans = Vec::new();
    let mut fenced = false;
    for line in text.lines() {
        if line.trim_start().starts_with("```") {
            fenced = !fenced;
            continue;
        }
        if fenced {
            spans.push(line.to_owned());
            continue;
        }
        let mut parts = line.split('`');
        parts.next();
        while let Some(span) = parts.next() {
            spans.push(span.to_owned());
            parts.next();
        }
    }
    let mut links = Vec::new();
    let mut rest = text;
    while let Some(i) = rest.find("](") {
        rest = &rest[i + 2..];
        if let Some(end) = rest.find(')') {
            links.push(rest[..end].to_owned());
        }
    }
    (spans, links)
}

/// A span that is one token citing a path of the repository, without placeholders.
fn cited_path(token: &str) -> Option<&str> {
    let token = token.trim_end_matches([',', '.', ':', ';']);
    let plain = !token.contains(['<', '>', '*', '{', '}', '$', ' ', '…']) && !token.contains("...");
    (plain
        && ROOTS
            .iter()
            .any(|r| token.starts_with(r) && token.len() > r.len()))
    .then(|| token.split(['#', ':']).next().unwrap_or(token))
}

fn check(file: &str, text: &str, dir: &Path, tree: &Tree) -> Vec<Broken> {
    let broken = |cited: &str, why| Broken {
        file: file.to_owned(),
        cited: cited.to_owned(),
        why,
    };
    let mut found = Vec::new();
    let (spans, links) = citations(text);
    for span in &spans {
        for token in span.split_whitespace() {
            if let Some(path) = cited_path(token)
                && !path.starts_with("runs/")
                && !repo().join(path).exists()
            {
                found.push(broken(path, "no such path"));
            }
        }
        let words: Vec<&str> = span.split_whitespace().collect();
        for (i, w) in words.iter().enumerate() {
            if (*w == "longwall" || w.ends_with("/longwall"))
                && let Some(next) = words.get(i + 1)
                && next.chars().all(|c| c.is_ascii_lowercase())
                && !next.is_empty()
            {
                if !tree.commands.contains(*next) {
                    found.push(broken(&format!("longwall {next}"), "no such command"));
                } else if *next == "bench"
                    && let Some(what) = words.get(i + 2)
                    && what.chars().all(|c| c.is_ascii_lowercase())
                    && !what.is_empty()
                    && !tree.bench.contains(*what)
                {
                    found.push(broken(&format!("longwall bench {what}"), "no such bench"));
                }
            }
        }
        let key = span.trim();
        let dotted = key.contains('.')
            && key.split('.').all(|p| {
                !p.is_empty()
                    && p.chars()
                        .all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '_')
            });
        if dotted {
            let root = key.split('.').next().unwrap_or_default();
            let in_config = tree.config_roots.contains(root);
            let in_summary = tree.summary_roots.contains(root);
            if (in_config || in_summary)
                && !(in_config && tree.config_has(key))
                && !(in_summary && tree.summary_has(key))
            {
                found.push(broken(key, "no such config key or summary field"));
            }
        }
    }
    for link in &links {
        let target = link.split('#').next().unwrap_or_default();
        if target.is_empty() || target.contains("://") || target.starts_with("mailto:") {
            continue;
        }
        if !dir.join(target).exists() {
            found.push(broken(target, "a link to nothing"));
        }
    }
    found
}

fn doc_files() -> Vec<PathBuf> {
    let mut files = vec![repo().join("README.md"), repo().join("CHANGELOG.md")];
    let mut docs: Vec<PathBuf> = std::fs::read_dir(repo().join("docs"))
        .expect("docs/")
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|x| x == "md"))
        .collect();
    docs.sort();
    files.extend(docs);
    files
}

/// What the tree has, learnt once for both tests (it takes three short runs).
fn tree() -> &'static Tree {
    static TREE: std::sync::OnceLock<Tree> = std::sync::OnceLock::new();
    TREE.get_or_init(|| {
        let face = face_name("docs");
        let scratch_dir = scratch(&face);
        let tree = Tree::load(&scratch_dir, &face);
        let _ = std::fs::remove_dir_all(&scratch_dir);
        tree
    })
}

#[test]
fn every_path_key_and_command_the_docs_cite_exists() {
    let tree = tree();
    let mut broken = Vec::new();
    for file in doc_files() {
        let text = std::fs::read_to_string(&file).expect("a doc");
        let name = file
            .strip_prefix(repo())
            .unwrap_or(&file)
            .display()
            .to_string();
        broken.extend(check(
            &name,
            &text,
            file.parent().expect("a directory"),
            tree,
        ));
    }
    assert!(
        broken.is_empty(),
        "{} broken references:\n{}",
        broken.len(),
        listing(&broken)
    );
}

/// Each kind of bad reference is caught, and its good twin is not.
#[test]
fn a_planted_bad_reference_of_each_kind_fails() {
    let tree = tree();
    let docs = repo().join("docs");
    let planted = "\
Good: `crates/engine/src/support.rs`, `controller.stall_watch.on_stall`, `face.joint_stop_s`,
`controller.custom.name`, `longwall sim --preset longwall`, `longwall bench pass`, [c](control.md).

Bad: `crates/engine/src/nowhere.rs`, `controller.stall_watch.on_stal`, `face.joint_stop_ms`,
`longwall simulate`, `longwall bench nothing`, [n](nowhere.md).
";
    let found: Vec<String> = check("planted.md", planted, &docs, tree)
        .into_iter()
        .map(|b| b.cited)
        .collect();
    assert_eq!(
        found,
        [
            "crates/engine/src/nowhere.rs",
            "controller.stall_watch.on_stal",
            "face.joint_stop_ms",
            "longwall simulate",
            "longwall bench nothing",
            "nowhere.md",
        ],
    );
}

/// The pages whose every table must be written by a script (or marked as describing).
const MEASURED_PAGES: [&str; 2] = ["docs/results.md", "docs/performance.md"];

/// Tables outside a `<!-- table: … -->` block, script blocks whose script does not exist or
/// that carry no stamp of `scripts/tables.py`, and unclosed blocks.
fn unstamped_tables(file: &str, text: &str) -> Vec<Broken> {
    let broken = |cited: &str, why| Broken {
        file: file.to_owned(),
        cited: cited.to_owned(),
        why,
    };
    let mut found = Vec::new();
    // The block being read: its opening line, and whether a stamp was seen in it.
    let mut open: Option<(String, bool)> = None;
    let mut in_code = false;
    for line in text.lines() {
        if line.starts_with("```") {
            in_code = !in_code;
            continue;
        }
        if in_code {
            continue;
        }
        if let Some(head) = line
            .strip_prefix("<!-- table: ")
            .and_then(|l| l.strip_suffix(" -->"))
        {
            if let Some((previous, _)) = open.take() {
                found.push(broken(&previous, "a table block not closed"));
            }
            let script = head.split_whitespace().next().unwrap_or_default();
            if script != "described" && !repo().join(script).is_file() {
                found.push(broken(script, "a table block naming no script"));
            }
            open = Some((head.to_owned(), script == "described"));
        } else if line == "<!-- /table -->" {
            match open.take() {
                Some((head, false)) => found.push(broken(&head, "a table with no stamp")),
                Some(_) => {}
                None => found.push(broken(line, "a table block closed twice")),
            }
        } else if line.starts_with("*Written by `") {
            if let Some((_, stamped)) = open.as_mut() {
                *stamped = true;
            }
        } else if line.starts_with('|') && open.is_none() {
            found.push(broken(line, "a table no script writes"));
        }
    }
    if let Some((head, _)) = open {
        found.push(broken(&head, "a table block not closed"));
    }
    found
}

#[test]
fn every_table_of_figures_is_written_and_stamped_by_a_script() {
    let mut broken = Vec::new();
    for page in MEASURED_PAGES {
        let text = std::fs::read_to_string(repo().join(page)).expect("a page");
        broken.extend(unstamped_tables(page, &text));
    }
    assert!(
        broken.is_empty(),
        "{} tables not written by a script (scripts/tables.py SCRIPT writes them):\n{}",
        broken.len(),
        listing(&broken)
    );
}

/// A loose table, an unstamped block, a block naming no script and an open block are caught;
/// a stamped block, a described one and a table in a code block are not.
#[test]
fn a_planted_unstamped_table_fails() {
    let planted = "\
<!-- table: scripts/face-tables.sh table2 -->
| a | b |
*Written by `scripts/face-tables.sh` on 2 × CPU, 2026-12-24, commit 0000000.*
<!-- /table -->
<!-- table: described -->
| c | d |
<!-- /table -->
```
| in code |
```
| loose |
<!-- table: scripts/face-tables.sh -->
| unstamped |
<!-- /table -->
<!-- table: scripts/nowhere.sh -->
*Written by `scripts/nowhere.sh` on 2 × CPU, 2026-12-24, commit 0000000.*
<!-- /table -->
<!-- table: described -->
";
    let found: Vec<(String, &str)> = unstamped_tables("planted.md", planted)
        .into_iter()
        .map(|b| (b.cited, b.why))
        .collect();
    assert_eq!(
        found,
        [
            ("| loose |".to_owned(), "a table no script writes"),
            ("scripts/face-tables.sh".to_owned(), "a table with no stamp"),
            (
                "scripts/nowhere.sh".to_owned(),
                "a table block naming no script"
            ),
            ("described".to_owned(), "a table block not closed"),
        ],
    );
}
