//! What a caller wants of a computation: the scalar outputs it will read (a sweep's
//! `[sweep] outputs`) and whether it has already checked the memory the options need. A
//! command computes every part of its result whose outputs are wanted, and skips the others
//! (`gait` the nonlinear check of eq. 11 and the band, for instance); the parts it computes
//! are computed exactly as without the selection, so a wanted output has the same bits.

/// The outputs a caller reads, by their flattened names (`eigenvalue`, `ipd.rho`).
#[derive(Debug, Clone, Default)]
pub struct Want {
    /// `None`: every output (the command line, `reproduce`, `run`).
    outputs: Option<Vec<String>>,
    /// The caller compared the memory the options need with the memory available (a sweep
    /// does it once, for its heaviest point), so the computation does not read it again.
    pub memory_checked: bool,
}

impl Want {
    /// Every output, and the memory checked by the computation itself.
    pub fn all() -> Want {
        Want::default()
    }

    /// Only `outputs` (flattened names).
    pub fn only(outputs: Vec<String>) -> Want {
        Want {
            outputs: Some(outputs),
            memory_checked: false,
        }
    }

    /// Whether every output is wanted.
    pub fn everything(&self) -> bool {
        self.outputs.is_none()
    }

    /// Whether the output `name` is wanted.
    pub fn wants(&self, name: &str) -> bool {
        self.outputs
            .as_ref()
            .is_none_or(|o| o.iter().any(|x| x == name))
    }

    /// Whether any of `names` is wanted.
    pub fn any(&self, names: &[&str]) -> bool {
        names.iter().any(|n| self.wants(n))
    }

    /// Whether some output of the nested object `prefix` (`band` for `band.gap_after`) is
    /// wanted.
    pub fn under(&self, prefix: &str) -> bool {
        self.outputs.as_ref().is_none_or(|o| {
            o.iter().any(|x| {
                x.strip_prefix(prefix)
                    .is_some_and(|rest| rest.starts_with('.'))
            })
        })
    }

    /// Whether every wanted output is one of `names` (false when every output is wanted).
    pub fn within(&self, names: &[&str]) -> bool {
        self.outputs
            .as_ref()
            .is_some_and(|o| o.iter().all(|x| names.contains(&x.as_str())))
    }

    /// The wanted outputs, `None` for all of them.
    pub fn outputs(&self) -> Option<&[String]> {
        self.outputs.as_deref()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn selections() {
        let all = Want::all();
        assert!(all.everything() && all.wants("x") && all.under("band") && !all.within(&["x"]));
        let some = Want::only(vec!["wavenumber".into(), "band.gap_after".into()]);
        assert!(!some.everything());
        assert!(some.wants("wavenumber") && !some.wants("eigenvalue"));
        assert!(some.any(&["eigenvalue", "wavenumber"]) && !some.any(&["eigenvalue"]));
        assert!(some.under("band") && !some.under("ban") && !some.under("ipd"));
        assert!(some.within(&["wavenumber", "band.gap_after", "x"]));
        assert!(!some.within(&["wavenumber"]));
    }
}
