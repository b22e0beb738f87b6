//! Layer 5 (document): the gallery's section of `report.md`, from its drawn animations or why there are none.

use std::fmt::Write as _;

use crate::figures::gallery::GalleryItem;

/// The gallery as a Markdown section, `prefix` being the gallery directory relative to the
/// report and `steps` the episode length shown.
pub(crate) fn section(items: &[GalleryItem], prefix: &str, steps: usize) -> String {
    let mut md = String::from("## Gallery\n\n");
    if items.is_empty() {
        md.push_str("No finished run of a set-size or learning-set series to show.\n");
        return md;
    }
    let _ = writeln!(
        md,
        "For the largest learning set of each task (on the paper's grid when a run learned on \
         it, else on a body set): each cluster's controller on up to three of the bodies it was \
         trained on and on one it never saw (the global grid's far corner; for a body-set run \
         that corner placed in the run's body space), the first {steps} steps from the \
         reference start.\n"
    );
    for it in items {
        let bodies: Vec<String> = it
            .bodies
            .iter()
            .zip(&it.rewards)
            .map(|((b, own), r)| {
                format!(
                    "{b} {} (reward {r:.1})",
                    if *own { "trained on" } else { "unseen" }
                )
            })
            .collect();
        let set = match &it.learning {
            Some(l) => format!("learned on {l}"),
            None => format!("|M| = {}", it.set_size),
        };
        let _ = writeln!(
            md,
            "- {} {set}, cluster {} (`{}`): {}\n\n  ![{} cluster {}]({prefix}/{})\n",
            it.task,
            it.cluster,
            it.run.display(),
            bodies.join("; "),
            it.task,
            it.cluster,
            it.file.display()
        );
    }
    md
}

/// The section in place of the gallery when it could not be drawn, saying why.
pub(crate) fn not_rendered(reason: &dyn std::fmt::Display) -> String {
    format!("## Gallery\n\nNot rendered on this machine: {reason}\n")
}
