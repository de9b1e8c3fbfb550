//! The shape of the house: no file of src/ over 800 lines (main.rs at most 300), no import
//! cycle between the files of src/, every subcommand's `--help` runs and ends with examples,
//! and the README stays a manual whose two commands exist.
use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};
use std::process::Command;

const ROOT: &str = env!("CARGO_MANIFEST_DIR");

/// Every `.rs` file under `dir`.
fn rust_files(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            out.extend(rust_files(&path));
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
    out.sort();
    out
}

/// Which crate a file of src/ belongs to and its module path in it: the binary is main.rs
/// and src/cli/, the library everything else.
fn module_of(src: &Path, file: &Path) -> (&'static str, Vec<String>) {
    let rel = file.strip_prefix(src).unwrap().with_extension("");
    let mut parts: Vec<String> = rel.iter().map(|p| p.to_string_lossy().into()).collect();
    let krate = if parts[0] == "main" || parts[0] == "cli" {
        "bin"
    } else {
        "lib"
    };
    if matches!(
        parts.last().map(String::as_str),
        Some("mod" | "lib" | "main")
    ) {
        parts.pop();
    }
    (krate, parts)
}

/// The text with comments, string literals and char literals blanked out, so that neither
/// braces nor paths inside them count.
fn code_only(text: &str) -> String {
    let b: Vec<char> = text.chars().collect();
    let (mut out, mut i) = (String::with_capacity(b.len()), 0);
    while i < b.len() {
        match b[i] {
            '/' if b.get(i + 1) == Some(&'/') => {
                while i < b.len() && b[i] != '\n' {
                    i += 1;
                }
            }
            '/' if b.get(i + 1) == Some(&'*') => {
                let mut depth = 0;
                while i < b.len() {
                    if b[i] == '/' && b.get(i + 1) == Some(&'*') {
                        depth += 1;
                        i += 2;
                    } else if b[i] == '*' && b.get(i + 1) == Some(&'/') {
                        depth -= 1;
                        i += 2;
                        if depth == 0 {
                            break;
                        }
                    } else {
                        i += 1;
                    }
                }
                out.push(' ');
            }
            'r' if matches!(b.get(i + 1), Some('"' | '#'))
                && (i == 0 || !(b[i - 1].is_alphanumeric() || b[i - 1] == '_')) =>
            {
                let mut j = i + 1;
                while b.get(j) == Some(&'#') {
                    j += 1;
                }
                if b.get(j) != Some(&'"') {
                    out.push(b[i]);
                    i += 1;
                    continue;
                }
                let hashes = j - i - 1;
                i = j + 1;
                while i < b.len() {
                    if b[i] == '"' && (1..=hashes).all(|k| b.get(i + k) == Some(&'#')) {
                        i += hashes + 1;
                        break;
                    }
                    i += 1;
                }
                out.push_str("\"\"");
            }
            '"' => {
                i += 1;
                while i < b.len() && b[i] != '"' {
                    i += if b[i] == '\\' { 2 } else { 1 };
                }
                i += 1;
                out.push_str("\"\"");
            }
            // A char literal ('x', '\n', '\u{..}'), not a lifetime ('a).
            '\'' if b.get(i + 1) == Some(&'\\') || b.get(i + 2) == Some(&'\'') => {
                // Past the (maybe escaped) first char, then to the closing quote.
                i += if b[i + 1] == '\\' { 3 } else { 2 };
                while i < b.len() && b[i] != '\'' {
                    i += 1;
                }
                i += 1;
                out.push_str("' '");
            }
            c => {
                out.push(c);
                i += 1;
            }
        }
    }
    out
}

/// `a::{b, c::{d, e}}` → `a::b`, `a::c::d`, `a::c::e` (spaces already removed).
fn expand(path: &str) -> Vec<String> {
    let Some(open) = path.find('{') else {
        return vec![path.to_string()];
    };
    let (prefix, group) = (&path[..open], &path[open + 1..path.len() - 1]);
    let (mut parts, mut depth, mut start) = (Vec::new(), 0, 0);
    for (k, c) in group.char_indices() {
        match c {
            '{' => depth += 1,
            '}' => depth -= 1,
            ',' if depth == 0 => {
                parts.push(&group[start..k]);
                start = k + 1;
            }
            _ => {}
        }
    }
    parts.push(&group[start..]);
    parts
        .into_iter()
        .filter(|p| !p.is_empty())
        .flat_map(|p| expand(&format!("{prefix}{p}")))
        .collect()
}

/// The paths starting `crate::`, `super::` or `self::` in `code`, each with the module it
/// is written in (the file's, or an inline `mod name { .. }` inside it).
fn paths_in(code: &str, file_module: &[String]) -> Vec<(Vec<String>, String)> {
    let c: Vec<char> = code.chars().collect();
    let ident = |i: usize| -> (String, usize) {
        let mut j = i;
        while j < c.len() && (c[j].is_alphanumeric() || c[j] == '_') {
            j += 1;
        }
        (c[i..j].iter().collect(), j)
    };
    let skip_ws = |mut i: usize| {
        while i < c.len() && c[i].is_whitespace() {
            i += 1;
        }
        i
    };
    let (mut found, mut inline, mut depth, mut i) = (Vec::new(), Vec::new(), 0usize, 0);
    while i < c.len() {
        let boundary =
            i == 0 || !(c[i - 1].is_alphanumeric() || c[i - 1] == '_' || c[i - 1] == ':');
        match c[i] {
            '{' => {
                depth += 1;
                i += 1;
            }
            '}' => {
                depth -= 1;
                if inline.last().is_some_and(|&(_, d)| d == depth) {
                    inline.pop();
                }
                i += 1;
            }
            ch if boundary && (ch.is_alphabetic() || ch == '_') => {
                let (word, end) = ident(i);
                let module = || -> Vec<String> {
                    let mut m = file_module.to_vec();
                    m.extend(
                        inline
                            .iter()
                            .map(|(name, _): &(String, usize)| name.clone()),
                    );
                    m
                };
                if word == "mod" {
                    let (name, after) = ident(skip_ws(end));
                    if c.get(skip_ws(after)) == Some(&'{') {
                        inline.push((name, depth));
                        depth += 1;
                        i = skip_ws(after) + 1;
                        continue;
                    }
                } else if matches!(word.as_str(), "crate" | "super" | "self")
                    && c.get(end) == Some(&':')
                {
                    // The whole path, with any `{..}` groups, until it stops.
                    let (mut j, mut group) = (end, 0);
                    while j < c.len() {
                        let ch = c[j];
                        if ch == '{' {
                            group += 1;
                        } else if ch == '}' {
                            if group == 0 {
                                break;
                            }
                            group -= 1;
                        } else if group == 0
                            && !(ch.is_alphanumeric() || ch == '_' || ch == ':' || ch == '*')
                        {
                            break;
                        }
                        j += 1;
                    }
                    let text: String = c[i..j].iter().filter(|ch| !ch.is_whitespace()).collect();
                    for path in expand(&text) {
                        found.push((module(), path));
                    }
                    i = j;
                    continue;
                }
                i = end;
            }
            _ => i += 1,
        }
    }
    found
}

/// The file-level import graph of src/: file → the files its paths reach.
fn import_graph(src: &Path) -> BTreeMap<PathBuf, BTreeSet<PathBuf>> {
    let files = rust_files(src);
    let by_module: BTreeMap<(&str, Vec<String>), PathBuf> = files
        .iter()
        .map(|f| (module_of(src, f), f.clone()))
        .collect();
    let mut graph = BTreeMap::new();
    for file in &files {
        let (krate, file_module) = module_of(src, file);
        let code = code_only(&std::fs::read_to_string(file).unwrap());
        let mut reaches = BTreeSet::new();
        for (module, path) in paths_in(&code, &file_module) {
            let mut segments = path.split("::").filter(|s| !s.is_empty()).peekable();
            let mut base = module;
            if segments.peek() == Some(&"crate") {
                base.clear();
                segments.next();
            }
            while let Some(&s) = segments.peek() {
                match s {
                    "super" => {
                        base.pop();
                    }
                    "self" => {}
                    _ => break,
                }
                segments.next();
            }
            base.extend(segments.map(String::from));
            // The longest prefix that is a file's module.
            let target = (0..=base.len())
                .rev()
                .find_map(|n| by_module.get(&(krate, base[..n].to_vec())));
            if let Some(target) = target.filter(|t| *t != file) {
                reaches.insert(target.clone());
            }
        }
        graph.insert(file.clone(), reaches);
    }
    graph
}

/// A cycle through the graph, if there is one (as the files on it, in order).
fn find_cycle(graph: &BTreeMap<PathBuf, BTreeSet<PathBuf>>) -> Option<Vec<PathBuf>> {
    fn visit(
        node: &PathBuf,
        graph: &BTreeMap<PathBuf, BTreeSet<PathBuf>>,
        stack: &mut Vec<PathBuf>,
        done: &mut BTreeSet<PathBuf>,
    ) -> Option<Vec<PathBuf>> {
        if let Some(at) = stack.iter().position(|n| n == node) {
            return Some(stack[at..].to_vec());
        }
        if done.contains(node) {
            return None;
        }
        stack.push(node.clone());
        for next in &graph[node] {
            if let Some(cycle) = visit(next, graph, stack, done) {
                return Some(cycle);
            }
        }
        stack.pop();
        done.insert(node.clone());
        None
    }
    let mut done = BTreeSet::new();
    graph
        .keys()
        .find_map(|n| visit(n, graph, &mut Vec::new(), &mut done))
}

#[test]
fn no_file_of_src_imports_a_file_that_imports_it_back() {
    let graph = import_graph(&Path::new(ROOT).join("src"));
    if let Some(cycle) = find_cycle(&graph) {
        let names: Vec<String> = cycle.iter().map(|p| p.display().to_string()).collect();
        panic!("import cycle: {} → back to the first", names.join(" → "));
    }
    // The graph is real: the sim node reaches its session, the learner its collector.
    let src = Path::new(ROOT).join("src");
    assert!(graph[&src.join("ros/sim/node.rs")].contains(&src.join("ros/sim/session.rs")));
    assert!(graph[&src.join("ros/learner/node.rs")].contains(&src.join("ros/learner/collector.rs")));
}

/// The checker finds the kind of cycle the house had (trainer ↔ run_log), through `use`
/// groups, inline test modules and `super::` alike, and nothing in comments or strings.
#[test]
fn the_cycle_checker_finds_a_cycle_and_ignores_comments_and_strings() {
    let dir = tempfile::tempdir().unwrap();
    let src = dir.path();
    std::fs::create_dir(src.join("learn")).unwrap();
    std::fs::write(src.join("lib.rs"), "pub mod learn;\n").unwrap();
    std::fs::write(
        src.join("learn/mod.rs"),
        "pub mod a;\npub mod b;\npub mod c;\n",
    )
    .unwrap();
    std::fs::write(
        src.join("learn/a.rs"),
        "use super::{b::B, c};\n// crate::learn::c is a comment\nconst S: &str = \"super::c\";\n",
    )
    .unwrap();
    std::fs::write(src.join("learn/b.rs"), "pub struct B;\n").unwrap();
    std::fs::write(
        src.join("learn/c.rs"),
        "#[cfg(test)]\nmod tests {\n    use super::super::a;\n}\n",
    )
    .unwrap();
    let graph = import_graph(src);
    assert_eq!(graph[&src.join("learn/a.rs")].len(), 2);
    let cycle = find_cycle(&graph).expect("a → c → a");
    assert_eq!(cycle.len(), 2);
    std::fs::write(
        src.join("learn/c.rs"),
        "// super::a\nconst C: char = '{';\n",
    )
    .unwrap();
    assert_eq!(find_cycle(&import_graph(src)), None);
}

#[test]
fn no_file_of_src_is_over_800_lines_and_main_rs_is_at_most_300() {
    let src = Path::new(ROOT).join("src");
    for file in rust_files(&src) {
        let lines = std::fs::read_to_string(&file).unwrap().lines().count();
        let limit = if file == src.join("main.rs") {
            300
        } else {
            800
        };
        assert!(
            lines <= limit,
            "{} has {lines} lines (at most {limit})",
            file.display()
        );
    }
}

fn lander(args: &[&str]) -> String {
    let out = Command::new(env!("CARGO_BIN_EXE_lander"))
        .args(args)
        .output()
        .unwrap();
    assert!(out.status.success(), "lander {args:?}: {out:?}");
    String::from_utf8(out.stdout).unwrap()
}

#[test]
fn every_subcommand_s_help_runs_with_a_purpose_and_ends_with_examples() {
    let help = lander(&["--help"]);
    let commands: Vec<&str> = help
        .lines()
        .skip_while(|l| !l.starts_with("Commands:"))
        .skip(1)
        .take_while(|l| l.starts_with("  "))
        .filter_map(|l| {
            let mut words = l.split_whitespace();
            let name = words.next()?;
            assert!(words.next().is_some(), "`{name}` has no one-line purpose");
            Some(name)
        })
        .filter(|&name| name != "help")
        .collect();
    assert!(commands.len() >= 13, "{commands:?}");
    for name in commands {
        let mut path = vec![name];
        if name == "bench" {
            for what in ["sim", "topics", "learn"] {
                let help = lander(&["bench", what, "--help"]);
                assert!(help.contains("Usage: lander bench"), "{what}");
            }
        }
        path.push("--help");
        let text = lander(&path);
        let tail: Vec<&str> = text.trim_end().lines().rev().take(3).collect();
        assert!(
            text.contains("\nExamples:\n")
                && tail.iter().any(|l| l.trim_start().starts_with("lander ")),
            "`lander {name} --help` does not end with examples:\n{text}"
        );
    }
}

#[test]
fn the_readme_is_a_manual_whose_two_commands_exist() {
    let readme = std::fs::read_to_string(Path::new(ROOT).join("README.md")).unwrap();
    let lines = readme.lines().count();
    assert!(
        lines <= 250,
        "README.md has {lines} lines (a manual: at most 250)"
    );
    // The two commands of a fresh machine: the main job, and every test.
    for script in ["launch_scripts/run.sh", "launch_scripts/test.sh"] {
        assert!(readme.contains(&format!("bash {script}")), "{script}");
        assert!(Path::new(ROOT).join(script).is_file(), "{script}");
    }
    // Every manual page the README links to is there.
    for link in readme.split("](").skip(1) {
        let target = link.split([')', '#']).next().unwrap();
        if !target.starts_with("http") && !target.is_empty() {
            assert!(
                Path::new(ROOT).join(target).exists(),
                "README links to {target}"
            );
        }
    }
}
