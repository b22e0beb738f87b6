//! `docs/cli.md`: every command's `--help`, as the binary prints it, in one page.
use clap::CommandFactory;

/// The command-line reference in Markdown: one section per command, its long help verbatim.
pub fn markdown() -> String {
    let mut root = crate::args::Cli::command();
    root.build();
    let mut out = String::from(
        "# Command-line reference\n\n\
         Every command's `--help`, as `generalist` prints it. Generated from the binary's own \
         definitions: `UPDATE_DOCS=1 cargo test -p generalist-cli --test docs` rewrites this \
         file; the same test without `UPDATE_DOCS` fails when it is out of date.\n",
    );
    let mut todo = vec![root];
    while let Some(mut cmd) = todo.pop() {
        let name = cmd.get_bin_name().unwrap_or(cmd.get_name()).to_string();
        let help = cmd.render_long_help().to_string();
        out.push_str(&format!(
            "\n## `{name}`\n\n```text\n{}\n```\n",
            help.trim_end()
        ));
        let mut subs: Vec<clap::Command> = cmd.get_subcommands().cloned().collect();
        subs.reverse();
        todo.extend(subs);
    }
    out
}

/// Every long flag any command takes (`--help` and `--version` included).
pub fn long_flags() -> Vec<String> {
    let mut root = crate::args::Cli::command();
    root.build();
    let mut flags = vec!["--help".to_string(), "--version".to_string()];
    let mut todo = vec![root];
    while let Some(cmd) = todo.pop() {
        for a in cmd.get_arguments() {
            if let Some(l) = a.get_long() {
                flags.push(format!("--{l}"));
            }
            for alias in a.get_all_aliases().unwrap_or_default() {
                flags.push(format!("--{alias}"));
            }
        }
        todo.extend(cmd.get_subcommands().cloned());
    }
    flags.sort();
    flags.dedup();
    flags
}
