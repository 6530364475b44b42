//! The typed errors of the verb model.

use thiserror::Error;

/// Everything that can go wrong in the verb model. Callers add the file and line.
#[derive(Debug, Error, Clone, PartialEq, Eq)]
pub enum VfsmError {
    /// Text that does not parse (an atom, a signature, a definition).
    #[error("cannot parse `{text}`: {reason}")]
    Syntax {
        /// The offending text.
        text: String,
        /// What is wrong with it.
        reason: String,
    },
    /// A role-level proposition names a role the verb does not have.
    #[error("unknown role `{role}` in `{proposition}`; the verb's roles are {signature}")]
    UnknownRole {
        /// The role name.
        role: String,
        /// The proposition it appeared in.
        proposition: String,
        /// The verb's signature.
        signature: String,
    },
    /// A predicate used with two different numbers of arguments.
    #[error("predicate `{predicate}` takes {expected} argument(s) elsewhere but {found} here")]
    ArityMismatch {
        /// The predicate name.
        predicate: String,
        /// Its arity at first use.
        expected: usize,
        /// The arity here.
        found: usize,
    },
    /// More than 2^32 propositions.
    #[error("too many distinct propositions")]
    TooManyPropositions,
    /// A saved model of a format version this release does not read.
    #[error("verb model format version {found} is not supported (this release reads version {supported}); re-save it with a matching release")]
    FormatVersion {
        /// The version in the file.
        found: u32,
        /// The version this release reads.
        supported: u32,
    },
    /// A saved model that is not internally consistent.
    #[error("invalid verb model: {0}")]
    InvalidModel(String),
    /// A definition names a verb that was not supplied.
    #[error("definition uses verb `{0}`, which is not among the given models")]
    UnknownVerb(String),
    /// A definition calls a verb with the wrong number of roles, or names an unknown role.
    #[error("in definition `{definition}`: {reason}")]
    BadDefinition {
        /// The definition text.
        definition: String,
        /// What is wrong.
        reason: String,
    },
    /// Recognition would have to try too many bindings of objects to roles.
    #[error("{count} ways to bind {objects} object(s) to the roles of {signature}; more than the limit of {limit}: give a binding")]
    TooManyBindings {
        /// How many bindings there are.
        count: u128,
        /// The number of objects.
        objects: usize,
        /// The verb.
        signature: String,
        /// The limit.
        limit: usize,
    },
    /// JSON that does not have the verb model's shape.
    #[error("malformed verb model JSON: {0}")]
    Json(String),
}
