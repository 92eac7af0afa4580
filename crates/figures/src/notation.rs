//! Names with real sub- and superscripts, and the names of the entries of U₀(t).

/// `s` in Unicode superscripts (digits, signs, parentheses, i, j, n, T); other characters are
/// kept as they are.
pub fn sup(s: &str) -> String {
    s.chars()
        .map(|c| match c {
            '0' => '⁰',
            '1' => '¹',
            '2' => '²',
            '3' => '³',
            '4' => '⁴',
            '5' => '⁵',
            '6' => '⁶',
            '7' => '⁷',
            '8' => '⁸',
            '9' => '⁹',
            '+' => '⁺',
            '-' | '−' => '⁻',
            '=' => '⁼',
            '(' => '⁽',
            ')' => '⁾',
            'i' => 'ⁱ',
            'j' => 'ʲ',
            'n' => 'ⁿ',
            'T' => 'ᵀ',
            c => c,
        })
        .collect()
}

/// `s` in Unicode subscripts (digits, signs, parentheses and the letters Unicode has); other
/// characters are kept as they are.
pub fn sub(s: &str) -> String {
    s.chars()
        .map(|c| match c {
            '0' => '₀',
            '1' => '₁',
            '2' => '₂',
            '3' => '₃',
            '4' => '₄',
            '5' => '₅',
            '6' => '₆',
            '7' => '₇',
            '8' => '₈',
            '9' => '₉',
            '+' => '₊',
            '-' | '−' => '₋',
            '=' => '₌',
            '(' => '₍',
            ')' => '₎',
            'a' => 'ₐ',
            'e' => 'ₑ',
            'h' => 'ₕ',
            'i' => 'ᵢ',
            'j' => 'ⱼ',
            'k' => 'ₖ',
            'l' => 'ₗ',
            'm' => 'ₘ',
            'n' => 'ₙ',
            'o' => 'ₒ',
            'p' => 'ₚ',
            'r' => 'ᵣ',
            's' => 'ₛ',
            't' => 'ₜ',
            'u' => 'ᵤ',
            'v' => 'ᵥ',
            'x' => 'ₓ',
            c => c,
        })
        .collect()
}

/// The layout of the past window U₀(t) that the gains K^i_1(T) multiply:
/// U₀(t) = col(u_{t−T_ini}, …, u_{t−1}, y_{t−T_ini}, …, y_{t−1}) — all inputs oldest first,
/// then all outputs oldest first, each vector's components in order, the inputs of player 1
/// first.
///
/// An entry is named by the sample it holds at the first stage, t = 1, where the window
/// covers the times k = 1 − T_ini, …, 0 (0 is the latest sample):
///
/// - `uʲₖ`: player j's input at time k (`uʲₖ,ᵣ` for input r when player j has several);
/// - `yₖ,ₗ`: output l at time k (`yₖ` when there is one output).
///
/// With T_ini = 2, two players of one input each and two outputs, the eight entries are
/// u¹₋₁ u²₋₁ u¹₀ u²₀ y₋₁,₁ y₋₁,₂ y₀,₁ y₀,₂.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct WindowLayout {
    /// T_ini ≥ 1.
    pub t_ini: usize,
    /// m_i, the inputs of each player, in player order.
    pub inputs: Vec<usize>,
    /// p, the outputs.
    pub outputs: usize,
}

impl WindowLayout {
    /// The number of entries, T_ini (m + p).
    pub fn len(&self) -> usize {
        self.t_ini * (self.inputs.iter().sum::<usize>() + self.outputs)
    }

    /// Whether the window is empty.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The times k = 1 − T_ini, …, 0 as subscripts.
    fn times(&self) -> impl Iterator<Item = String> + '_ {
        (0..self.t_ini).map(move |j| sub(&(j as i64 + 1 - self.t_ini as i64).to_string()))
    }

    /// The name of each entry, in the order of U₀(t).
    pub fn labels(&self) -> Vec<String> {
        let mut out = Vec::with_capacity(self.len());
        for k in self.times() {
            for (i, &m) in self.inputs.iter().enumerate() {
                let player = sup(&(i + 1).to_string());
                for c in 0..m {
                    out.push(if m == 1 {
                        format!("u{player}{k}")
                    } else {
                        format!("u{player}{k},{}", sub(&(c + 1).to_string()))
                    });
                }
            }
        }
        for k in self.times() {
            for l in 0..self.outputs {
                out.push(if self.outputs == 1 {
                    format!("y{k}")
                } else {
                    format!("y{k},{}", sub(&(l + 1).to_string()))
                });
            }
        }
        out
    }

    /// One line that explains the names, for the foot of a figure.
    pub fn notation(&self) -> String {
        let times: Vec<String> = (0..self.t_ini)
            .map(|j| {
                (j as i64 + 1 - self.t_ini as i64)
                    .to_string()
                    .replace('-', "−")
            })
            .collect();
        let span = match times.as_slice() {
            [] => String::new(),
            [only] => only.clone(),
            [first, last] => format!("{first}, {last}"),
            [first, .., last] => format!("{first} … {last}"),
        };
        let u = if self.inputs.iter().any(|&m| m > 1) {
            "uʲₖ,ᵣ input r of player j"
        } else {
            "uʲₖ input of player j"
        };
        let y = if self.outputs == 1 {
            "yₖ output"
        } else {
            "yₖ,ₗ output l"
        };
        format!("entries of U₀(1): {u}, {y}, at time k = {span}")
    }
}

/// `K^i_1(T)` for player `i` (1-based), with real scripts.
pub(crate) fn gain_k(i: usize) -> String {
    format!("K{}₁(T)", sup(&i.to_string()))
}

/// `L^i_1(T)` for player `i` (1-based).
pub(crate) fn gain_l(i: usize) -> String {
    format!("L{}₁(T)", sup(&i.to_string()))
}

/// `J̃^i(T)` for player `i` (1-based).
pub(crate) fn cost_tilde(i: usize) -> String {
    format!("J̃{}(T)", sup(&i.to_string()))
}

/// `J^i(x₁)` for player `i` (1-based).
pub(crate) fn cost_known(i: usize) -> String {
    format!("J{}(x₁)", sup(&i.to_string()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_paper_window() {
        let w = WindowLayout {
            t_ini: 2,
            inputs: vec![1, 1],
            outputs: 2,
        };
        assert_eq!(w.len(), 8);
        assert_eq!(
            w.labels(),
            [
                "u¹₋₁",
                "u²₋₁",
                "u¹₀",
                "u²₀",
                "y₋₁,₁",
                "y₋₁,₂",
                "y₀,₁",
                "y₀,₂"
            ]
        );
        assert!(w.notation().contains("k = −1, 0"), "{}", w.notation());
    }

    #[test]
    fn several_inputs_and_one_output() {
        let w = WindowLayout {
            t_ini: 1,
            inputs: vec![2, 1],
            outputs: 1,
        };
        assert_eq!(w.labels(), ["u¹₀,₁", "u¹₀,₂", "u²₀", "y₀"]);
        assert_eq!(gain_k(12), "K¹²₁(T)");
        assert_eq!(cost_tilde(2), "J̃²(T)");
        assert_eq!(cost_known(1), "J¹(x₁)");
    }
}
