//! What the repository holds: sources, not the output of somebody's run.

use std::process::Command;

/// `git` in the crate's folder, or `None` where the crate is not a git checkout.
fn git(args: &[&str]) -> Option<std::process::Output> {
    let output = Command::new("git")
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .ok()?;
    Some(output)
}

#[test]
fn no_run_output_is_committed_and_git_ignores_every_out_folder() {
    let Some(files) = git(&["ls-files"]).filter(|o| o.status.success()) else {
        eprintln!("not a git checkout: the repository's contents are not checked here");
        return;
    };
    let files = String::from_utf8_lossy(&files.stdout);
    let committed: Vec<&str> = files
        .lines()
        .filter(|f| f.starts_with("out/") || f.contains("/out/"))
        .collect();
    assert!(
        committed.is_empty(),
        "run output is committed: {committed:?}"
    );
    for path in [
        "out/summary.json",
        "scenarios/out/summary.json",
        "examples/x/out/a.rrd",
    ] {
        let ignored = git(&["check-ignore", "-q", "--no-index", path]).expect("git runs");
        assert!(ignored.status.success(), "{path} is not ignored");
    }
}

/// Every command docs/ci.md's CI jobs run is one `.ci/run` runs as written (so the jobs are tried
/// on every change), and the README's test command is one of them.
#[test]
fn the_ci_jobs_in_the_docs_run_only_commands_ci_runs() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let read = |p: &str| std::fs::read_to_string(root.join(p)).expect(p);
    let ci: Vec<String> = read(".ci/run")
        .lines()
        .map(|l| l.trim().to_string())
        .collect();
    let docs = read("docs/ci.md");
    let mut commands = Vec::new();
    let mut fenced = false;
    for line in docs.lines() {
        if line.starts_with("```") {
            fenced = !fenced;
            continue;
        }
        let line = line.trim();
        let command = line
            .strip_prefix("run: ")
            .or_else(|| line.strip_prefix("- "))
            .unwrap_or(line);
        if fenced
            && ["sh ", "cargo ", "MJHARNESS_"]
                .iter()
                .any(|p| command.starts_with(p))
        {
            commands.push(command.to_string());
        }
    }
    assert!(commands.len() >= 6, "{commands:?}");
    for command in &commands {
        assert!(
            ci.contains(command),
            "docs/ci.md runs `{command}`, which .ci/run does not"
        );
    }
    assert!(read("README.md").contains("\ncargo test --release\n"));
    assert!(ci.contains(&"cargo test --release".to_string()));
}
