//! The closed-form solution of the Lagrange equations (2) for the unknowns
//! R_x, R_y, the ground moment and the joint moments m_i ("the superfluous
//! equations (2) are used for the determination of the muscle moments"),
//! row by row, or why it is not offered.

use super::{kappa, DeriveError, Equations, SolutionStep};
use crate::algebra::{Poly, Var};
use crate::rational::Rational;
use crate::spec::Model;

/// Rows of the linear system in the unknowns: the whole-body force balance
/// in x and y (the base coordinates' equations) and, for each segment k,
/// the moment balance of its subtree, Σ_{i ∈ sub(k)} κ_k κ_i E_i, in which the
/// moments of the joints inside the subtree cancel. The rows are then solved
/// by forward substitution wherever a row holds one unsolved unknown with a
/// constant coefficient.
pub(super) fn solve(eq: &Equations) -> Result<Vec<SolutionStep>, DeriveError> {
    let model = &eq.model;
    let n = model.segments.len();
    let nu = eq.symbols.unknowns.len();
    let file = model.path.clone();
    let names = |us: &[usize]| {
        us.iter()
            .map(|&u| eq.symbols.unknowns[u].name.as_str())
            .collect::<Vec<_>>()
            .join(", ")
    };
    let mut rows: Vec<(String, Vec<(usize, i64)>)> = vec![
        (
            format!(
                "force balance along x (equation of {})",
                eq.symbols.coords[n].name
            ),
            vec![(n, 1)],
        ),
        (
            format!(
                "force balance along y (equation of {})",
                eq.symbols.coords[n + 1].name
            ),
            vec![(n + 1, 1)],
        ),
    ];
    for k in 0..n {
        let kk = kappa(model.segments[k].direction);
        let w = model
            .subtree(k)
            .into_iter()
            .map(|i| (i, kk * kappa(model.segments[i].direction)))
            .collect();
        let label = match &model.segments[k].joint {
            Some(j) => format!(
                "moment balance of the subtree of {} about the {} joint",
                model.segments[k].name, j.name
            ),
            None => format!(
                "moment balance of the whole body (subtree of {})",
                model.segments[k].name
            ),
        };
        rows.push((label, w));
    }
    // Coefficient of each unknown in each row.
    let coef: Vec<Vec<Poly>> = rows
        .iter()
        .map(|(_, w)| {
            let f = Poly::sum(
                w.iter()
                    .map(|&(q, s)| eq.lagrange[q].force.scale(Rational::int(s)))
                    .collect::<Vec<_>>()
                    .iter(),
            );
            (0..nu).map(|u| f.coefficient(Var::unknown(u))).collect()
        })
        .collect();
    let mut solved = vec![false; nu];
    let mut used = vec![false; rows.len()];
    let mut steps = Vec::new();
    loop {
        let mut progress = false;
        for r in 0..rows.len() {
            if used[r] {
                continue;
            }
            let open: Vec<usize> = (0..nu)
                .filter(|&u| !solved[u] && !coef[r][u].is_zero())
                .collect();
            if let [u] = open[..] {
                if let Some(pivot) = coef[r][u].as_constant() {
                    // Keep the pivot positive: flip the row if needed.
                    let sign = if pivot.is_negative() { -1 } else { 1 };
                    let pivot = pivot * Rational::int(sign);
                    used[r] = true;
                    solved[u] = true;
                    progress = true;
                    steps.push(SolutionStep {
                        unknown: u,
                        label: rows[r].0.clone(),
                        weights: rows[r].1.iter().map(|&(q, w)| (q, w * sign)).collect(),
                        pivot,
                        others: (0..nu)
                            .filter(|&v| v != u && !coef[r][v].is_zero())
                            .map(|v| (v, coef[r][v].scale(Rational::int(sign))))
                            .collect(),
                    });
                }
            }
        }
        if !progress {
            break;
        }
    }
    if steps.len() < nu {
        let open: Vec<usize> = (0..nu).filter(|&u| !solved[u]).collect();
        let empty: Vec<&str> = (0..rows.len())
            .filter(|&r| !used[r] && coef[r].iter().all(|c| c.is_zero()))
            .map(|r| rows[r].0.as_str())
            .collect();
        let detail = if empty.is_empty() {
            format!(
                "the unknowns {} cannot be separated by the equations",
                names(&open)
            )
        } else {
            format!(
                "no unknown acts in the {}, so {} cannot be found from it",
                empty.join("; "),
                names(&open)
            )
        };
        return Err(DeriveError::Underdetermined {
            file,
            at: eq.symbols.unknowns[open[0]].span,
            detail,
        });
    }
    Ok(steps)
}

/// Why a spec with load contacts only has no closed form.
pub(super) fn no_closed_form(model: &Model) -> String {
    format!(
        "the spec has no reaction contact (only load contacts: {}), so there are no unknown reactions to solve for; \
         the closed-form inverse dynamics is not offered. The equations of motion, the inverse dynamics with known \
         loads and forward dynamics are.",
        model
            .contacts
            .iter()
            .filter_map(|c| c.name.as_deref())
            .collect::<Vec<_>>()
            .join(", ")
    )
}
