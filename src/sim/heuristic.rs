//! Gymnasium's reference controller (`heuristic` in lunar_lander.py).
use super::action::Action;

/// In float32 as NumPy 2 computes it: the observation is a float32 array, and a Python
/// float meeting a float32 scalar is cast to float32 (NEP 50).
pub fn heuristic(s: &[f32; 8], continuous: bool) -> Action {
    let angle_targ = (s[0] * 0.5 + s[2] * 1.0).clamp(-0.4, 0.4);
    let hover_targ = 0.55 * s[0].abs();
    let mut angle_todo = (angle_targ - s[4]) * 0.5 - s[5] * 1.0;
    let mut hover_todo = (hover_targ - s[1]) * 0.5 - s[3] * 0.5;
    if s[6] != 0.0 || s[7] != 0.0 {
        angle_todo = 0.0;
        hover_todo = -s[3] * 0.5;
    }
    if continuous {
        Action::Continuous([
            (hover_todo * 20.0 - 1.0).clamp(-1.0, 1.0) as f64,
            (-angle_todo * 20.0).clamp(-1.0, 1.0) as f64,
        ])
    } else if hover_todo > angle_todo.abs() && hover_todo > 0.05 {
        Action::Discrete(2)
    } else if angle_todo < -0.05 {
        Action::Discrete(3)
    } else if angle_todo > 0.05 {
        Action::Discrete(1)
    } else {
        Action::Discrete(0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn falling_fast_fires_the_main_engine() {
        let s = [0.0, 0.5, 0.0, -1.0, 0.0, 0.0, 0.0, 0.0];
        assert_eq!(heuristic(&s, false), Action::Discrete(2));
    }

    #[test]
    fn tilted_left_fires_the_right_engine() {
        // angle_todo = 0.5 * (0 - 0.3) = -0.15 < -0.05, hover_todo = -0.25.
        let s = [0.0, 0.5, 0.0, 0.0, 0.3, 0.0, 0.0, 0.0];
        assert_eq!(heuristic(&s, false), Action::Discrete(3));
        assert_eq!(heuristic(&s, true), Action::Continuous([-1.0, 1.0]));
    }

    /// Regression: Gymnasium's heuristic computes in float32 (a float32 observation under
    /// NumPy 2). In f64 this state's side throttle came out 0.037743777 where Gymnasium's is
    /// 0.037743755, and every continuous episode's return drifted off Gymnasium's in its
    /// sixth digit.
    #[test]
    fn regression_continuous_actions_are_computed_in_float32() {
        let s = [
            0.035740428,
            0.0033585578,
            0.022965545,
            -0.032434437,
            0.036317892,
            0.004146122,
            0.0,
            0.0,
        ];
        let expected = [-0.5126688480377197, 0.03774375468492508];
        assert_eq!(heuristic(&s, true), Action::Continuous(expected));
    }
}
