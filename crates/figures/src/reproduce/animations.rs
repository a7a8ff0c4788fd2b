//! The two animations of the report: the Figure 7 optimal gait and a Fang et al. gait, each as
//! an animated SVG and GIF (`crate::animate`: the nonlinear dynamics of eq. 11, strains scaled
//! to a visible amplitude), with the claim that the body moves forward.

use super::{FANG_GAIT, FIG7, Section, claim, source};
use anyhow::Result;
use std::path::Path;

pub(super) fn animations(dir: &Path) -> Result<Section> {
    let mut sec = Section::new(
        "animations",
        "Animations: the Figure 7 optimal gait and a Fang et al. gait",
        "The optimal gait as a crawler: segments coloured by strain (blue contracted, red \
         extended), the body moving by the nonlinear dynamics (11). The linear theory fixes the \
         gait's shape, not its size, so the strains are scaled to a visible amplitude.",
    );
    for (f, stem) in [(FIG7, "anim_fig7_gait"), (FANG_GAIT, "anim_fang_gait")] {
        sec.scenarios.push(f.0.into());
        let src = source(f);
        let (crawler, history, title, caption) = crate::animate::from_scenario(&src, None)?;
        let frames = crate::animate::frames(&crawler, history.as_ref(), 2, 48)?;
        for ext in ["svg", "gif"] {
            let name = format!("{stem}.{ext}");
            crate::animate::write(&frames, &title, &caption, 2.0, &dir.join(&name))?;
            sec.files.push(name);
        }
        let x0 = &frames.nodes;
        let shift = x0.last().map(|v| v[0]).unwrap_or(0.0) - x0[0][0];
        sec.number(format!("{stem}: tail displacement over 2 periods"), shift);
        sec.claims.push(claim(
            format!("{stem}: the animated body moves forward (to the right)"),
            shift > 0.0,
            format!("x₀ moves by {shift:.6} in two periods"),
        ));
    }
    Ok(sec)
}
