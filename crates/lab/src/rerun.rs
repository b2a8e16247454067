//! The command line that reruns a report exactly, when there is one.
//!
//! `teachbots reproduce` sets the seed, `--quick` and `--trials`; everything else comes from
//! the built-in scenarios. Settings made another way (the library, a test) have no such
//! command, and the report says so instead of printing one that would run something else.

use teachbots_sim::Scenario;

use crate::settings::Settings;

/// `teachbots reproduce …` for these settings, or None when no command line gives them.
pub fn command(set: &Settings, quick: bool) -> Option<String> {
    let ft = Scenario::builtin("follow-training").ok()?;
    let base = if quick {
        Settings::quick(set.seed)
    } else {
        Settings::full(set.seed)
    }
    .taught_in(&ft)
    .ok()?;
    let trials = if set.trials == base.trials {
        String::new()
    } else {
        format!(" --trials {}", set.trials)
    };
    (Settings {
        trials: set.trials,
        ..base
    } == *set)
        .then(|| {
            format!(
                "teachbots reproduce{} --seed {}{trials}",
                if quick { " --quick" } else { "" },
                set.seed
            )
        })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn taught(s: Settings) -> Settings {
        s.taught_in(&Scenario::builtin("follow-training").unwrap())
            .unwrap()
    }

    #[test]
    fn the_command_names_every_flag_that_changed_the_run() {
        let full = taught(Settings::full(1));
        assert_eq!(
            command(&full, false).as_deref(),
            Some("teachbots reproduce --seed 1")
        );
        let t = Settings {
            trials: 250,
            ..taught(Settings::quick(7))
        };
        assert_eq!(
            command(&t, true).as_deref(),
            Some("teachbots reproduce --quick --seed 7 --trials 250")
        );
        let other = Settings {
            e1_learn_s: 10.0,
            ..full
        };
        assert_eq!(command(&other, false), None);
    }
}
