//! The planning methods as a type: [`Method`], parsed from and shown as the names the planner's
//! `method` parameter, the model file's users and `packing eval` speak (`"beam3"`,
//! `"choice_medoid"`, ...).
//!
//! A name that is not a method is an error ([`UnknownMethod`]) that lists every valid name;
//! nothing falls back silently to another method.

use std::fmt;
use std::str::FromStr;

/// How to plan an order with a trained [`Model`](crate::Model).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Method {
    /// The paper's chain, beam width 1.
    Greedy,
    /// The paper's chain, modified beam search without a length limit.
    BeamN,
    /// The paper's chain, beam search in chunks of `chunk` objects, each from `start`.
    Beam3,
    /// The choice model, beam search: the mode.
    Choice,
    /// One order drawn from the choice model (seeded by the input).
    ChoiceSample,
    /// The most likely first object, then the rest by mean position over drawn orders.
    ChoiceMean,
    /// The most likely first object, then the drawn order that agrees most with the others.
    ChoiceMedoid,
    /// The most likely first object, then the Kemeny order of the rest.
    ChoiceConsensus,
    /// The baseline: mean position in training, then name.
    Frequency,
}

impl Method {
    /// Every method, in the order they are listed (errors, `Model::methods`, `packing eval`).
    pub const ALL: [Method; 9] = [
        Method::Greedy,
        Method::BeamN,
        Method::Beam3,
        Method::Choice,
        Method::ChoiceSample,
        Method::ChoiceMean,
        Method::ChoiceMedoid,
        Method::ChoiceConsensus,
        Method::Frequency,
    ];

    /// The method's name, as parsed by [`FromStr`].
    pub const fn name(self) -> &'static str {
        match self {
            Method::Greedy => "greedy",
            Method::BeamN => "beamN",
            Method::Beam3 => "beam3",
            Method::Choice => "choice",
            Method::ChoiceSample => "choice_sample",
            Method::ChoiceMean => "choice_mean",
            Method::ChoiceMedoid => "choice_medoid",
            Method::ChoiceConsensus => "choice_consensus",
            Method::Frequency => "frequency",
        }
    }

    /// Every name, comma-separated: `greedy, beamN, beam3, ...`.
    pub fn names() -> String {
        Method::ALL.map(Method::name).join(", ")
    }

    /// Plans with the paper's chain (`greedy`, `beamN`, `beam3`).
    pub const fn uses_chain(self) -> bool {
        matches!(self, Method::Greedy | Method::BeamN | Method::Beam3)
    }

    /// Plans with the choice model (`choice` and every `choice_*`).
    pub const fn uses_choice(self) -> bool {
        matches!(
            self,
            Method::Choice
                | Method::ChoiceSample
                | Method::ChoiceMean
                | Method::ChoiceMedoid
                | Method::ChoiceConsensus
        )
    }
}

impl fmt::Display for Method {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.pad(self.name())
    }
}

/// A method name that is none of [`Method::ALL`].
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown method {name:?}; known: {}", Method::names())]
pub struct UnknownMethod {
    pub name: String,
}

impl FromStr for Method {
    type Err = UnknownMethod;

    /// Exactly the names of [`Method::name`] (case matters: `beamN`).
    fn from_str(s: &str) -> Result<Method, UnknownMethod> {
        Method::ALL
            .into_iter()
            .find(|m| m.name() == s)
            .ok_or_else(|| UnknownMethod {
                name: s.to_string(),
            })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_method_parses_back_from_its_name() {
        for m in Method::ALL {
            assert_eq!(m.name().parse::<Method>(), Ok(m));
            assert_eq!(m.to_string(), m.name());
        }
        assert_eq!(
            Method::names(),
            "greedy, beamN, beam3, choice, choice_sample, choice_mean, choice_medoid, \
             choice_consensus, frequency"
        );
    }

    #[test]
    fn an_unknown_name_is_refused_with_the_valid_names() {
        for bad in ["", "nope", "BEAM3", "beamn", "choice_"] {
            let e = bad.parse::<Method>().unwrap_err();
            assert_eq!(e.name, bad);
            assert_eq!(
                e.to_string(),
                format!("unknown method {bad:?}; known: {}", Method::names())
            );
        }
    }

    #[test]
    fn chain_and_choice_methods_are_told_apart() {
        let chain: Vec<_> = Method::ALL.into_iter().filter(|m| m.uses_chain()).collect();
        assert_eq!(chain, [Method::Greedy, Method::BeamN, Method::Beam3]);
        assert!(Method::ALL
            .iter()
            .all(|m| m.uses_choice() == m.name().starts_with("choice")));
        assert!(!Method::Frequency.uses_chain() && !Method::Frequency.uses_choice());
    }
}
