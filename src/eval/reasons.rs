//! Plain words for goals a configuration or a result does not reach, from
//! [`Problem::diagnose`]: shared by `explain` and by `optimize`'s warning.

use crate::toc::scoring::{ConfigDiagnosis, GoalDiagnosis};
use crate::toc::{OptimizeResult, Problem};

/// Why one goal is or is not reached from one configuration ("" when it is reached).
pub fn goal_reason(g: &GoalDiagnosis) -> String {
    if let Some(st) = &g.stroke {
        if st.followed == st.waypoints {
            return String::new();
        }
        return format!(
            "stroke '{}' followed {:.0} % ({} of {} waypoints): {}",
            st.name,
            st.fraction * 100.0,
            st.followed,
            st.waypoints,
            st.why.as_deref().unwrap_or("lost")
        );
    }
    match (&g.blocked_by, g.ik_solutions, g.collision_free) {
        (_, 0, _) => "out of the arm's reach (no IK solution)".to_string(),
        (_, _, n) if n > 0 => String::new(),
        (Some((arm, other)), _, _) => format!("{arm} touches {other}"),
        (None, _, _) => "every arm solution collides".to_string(),
    }
}

/// Why a configuration reaches nothing at all, if it is the robot's body (not the arm).
pub fn body_reason(d: &ConfigDiagnosis) -> Option<String> {
    if d.keep_out {
        return Some("the base stands in a keep-out zone of the task".to_string());
    }
    let link = d.body_hit.as_ref()?;
    Some(match &d.body_hit_what {
        Some(what) => format!("the robot's {link} touches {what}"),
        None => format!("the robot's {link} touches the room"),
    })
}

/// Returned by `optimize --fail-if-unreachable` when a goal is reached by no configuration;
/// the process then exits with [`Unreachable::EXIT_CODE`].
#[derive(Debug)]
pub struct Unreachable {
    pub unreached: usize,
    pub goals: usize,
}

impl Unreachable {
    /// Distinct from 1 (an error), so scripts can tell "no answer" from "bad input".
    pub const EXIT_CODE: i32 = 2;
}

impl std::fmt::Display for Unreachable {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} of {} goals are not reachable (--fail-if-unreachable)",
            self.unreached, self.goals
        )
    }
}

impl std::error::Error for Unreachable {}

/// The goals `result` leaves unreached, and a report saying what blocks each one in each of
/// the result's configurations; None when every goal is reached.
pub fn unreached_report(
    problem: &Problem,
    result: &OptimizeResult,
    what: &str,
) -> Option<(Unreachable, String)> {
    let n = problem.goal_count();
    // With nothing reached the chosen set may be empty: explain the best attempt instead.
    let configs = if result.configs.is_empty() {
        result
            .by_cardinality
            .iter()
            .find(|s| !s.configs.is_empty())
            .map(|s| &s.configs[..])
            .unwrap_or(&[])
    } else {
        &result.configs[..]
    };
    let mut reached = vec![false; n];
    for c in configs {
        for &g in &c.goals_reached {
            if g < n {
                reached[g] = true;
            }
        }
    }
    let unreached = reached.iter().filter(|r| !**r).count();
    if unreached == 0 {
        return None;
    }
    let mut text = if unreached == n {
        format!(
            "no goal of task \"{}\" is reachable in {what}: the result's configuration{} {} \
             only the search's closest attempt, not a solution",
            problem.task.name,
            if configs.len() == 1 { "" } else { "s" },
            if configs.len() == 1 { "is" } else { "are" },
        )
    } else {
        format!(
            "{unreached} of {n} goals of task \"{}\" are not reachable in {what}",
            problem.task.name
        )
    };
    let diagnoses: Vec<ConfigDiagnosis> = configs
        .iter()
        .map(|c| problem.diagnose(&c.to_config(problem)))
        .collect();
    for (i, (c, d)) in configs.iter().zip(&diagnoses).enumerate() {
        text.push_str(&format!(
            "\n  config {}: base ({:.2}, {:.2}) yaw {:.0}°, torso {:.2}",
            i + 1,
            c.base[0],
            c.base[1],
            c.base[2].to_degrees(),
            c.torso
        ));
        if let Some(why) = body_reason(d) {
            text.push_str(&format!(": {why}, so it reaches no goal"));
        }
    }
    for (k, _) in reached.iter().enumerate().filter(|(_, r)| !**r) {
        let frame = problem.task.goals[k].frame;
        let whys: Vec<String> = diagnoses
            .iter()
            .enumerate()
            .filter(|(_, d)| body_reason(d).is_none())
            .filter_map(|(i, d)| {
                let why = goal_reason(d.goals.get(k)?);
                (!why.is_empty()).then(|| {
                    if diagnoses.len() > 1 {
                        format!("from config {}: {why}", i + 1)
                    } else {
                        why
                    }
                })
            })
            .collect();
        let whys = if whys.is_empty() {
            "the robot's body is blocked".to_string()
        } else {
            whys.join("; ")
        };
        text.push_str(&format!("\n  goal {k} ({frame}): {whys}"));
    }
    Some((
        Unreachable {
            unreached,
            goals: n,
        },
        text,
    ))
}
