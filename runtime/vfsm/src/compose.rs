//! Verbs defined from other verbs (Section IV-A): `then`, `or`, `while`, `and avoid`, with role
//! renaming.
//!
//! # Definitions
//!
//! ```text
//! go-via(R,W,T) = go(R,W) then go(R,T)
//! fetch(R,O,T)  = go(R,O) then deliver(R,O,T) while avoid-wall(R)
//! cross(R,S,P)  = go(R,S) and avoid touch(R,P)
//! ```
//!
//! Precedence, tightest first: `then`, then `while` / `and avoid`, then `or`; all left
//! associative; parentheses group. Every argument of a call must be a role of the defined verb.
//!
//! # Semantics (see `machine` for the tracker)
//!
//! - `M1 then M2`: M1's accepting state becomes M2's start, an entry state one phase later. Once
//!   it is active the tracker commits to M2: M1's violations count only until M1 is done, M2's
//!   from then on.
//! - `M1 or M2`: the two starts are merged and the result minimised. The tracker follows both
//!   branches at once, so a violation of either branch is a violation (violation wins ties, as
//!   everywhere). We do not determinise: the tracker runs sets of states, and determinising would
//!   give up absorbing acceptance. When one branch is a concatenation whose first part completes,
//!   the tracker commits to that branch.
//! - `M1 while M2`: M2 becomes a constraint track beside M1: success when M1 succeeds and M2 has
//!   not been violated, violation when either is. This is the product of the two machines
//!   tracked independently, kept as two tracks so its size is the sum, not the product.
//! - `M1 and avoid X`: like `while`, where carrying out X (X's acceptance) is the violation;
//!   X's own violations do not matter.
//!
//! Constraint tracks of a part apply to the whole trace of the composed verb.

use crate::error::VfsmError;
use crate::machine::{Machine, MachineBuilder, StateId, StateInfo, StateKind};
use crate::model::VerbModel;
use crate::vocab::{Proposition, PropositionTable, Signature};
use std::collections::HashMap;

/// A parsed definition.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Definition {
    /// The defined verb.
    pub head: Signature,
    /// Its body.
    pub body: Expr,
    /// The text it was parsed from.
    pub text: String,
}

/// The body of a definition.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Expr {
    /// A verb applied to roles of the defined verb.
    Call {
        /// The verb's name.
        verb: String,
        /// Role names of the defined verb, one per role of the called verb.
        args: Vec<String>,
    },
    /// `a then b`.
    Then(Box<Expr>, Box<Expr>),
    /// `a or b`.
    Or(Box<Expr>, Box<Expr>),
    /// `a while b`.
    While(Box<Expr>, Box<Expr>),
    /// `a and avoid b`.
    Avoid(Box<Expr>, Box<Expr>),
}

impl Expr {
    /// Every verb the expression calls.
    pub fn verbs(&self) -> Vec<&str> {
        match self {
            Expr::Call { verb, .. } => vec![verb.as_str()],
            Expr::Then(a, b) | Expr::Or(a, b) | Expr::While(a, b) | Expr::Avoid(a, b) => {
                let mut v = a.verbs();
                v.extend(b.verbs());
                v
            }
        }
    }
}

#[derive(Clone, Debug, PartialEq)]
enum Token {
    Word(String),
    Open,
    Close,
    Comma,
}

fn tokenize(text: &str) -> Vec<Token> {
    let mut out = Vec::new();
    let mut word = String::new();
    for c in text.chars() {
        let punct = match c {
            '(' => Some(Token::Open),
            ')' => Some(Token::Close),
            ',' => Some(Token::Comma),
            _ => None,
        };
        if punct.is_some() || c.is_whitespace() {
            if !word.is_empty() {
                out.push(Token::Word(std::mem::take(&mut word)));
            }
            out.extend(punct);
        } else {
            word.push(c);
        }
    }
    if !word.is_empty() {
        out.push(Token::Word(word));
    }
    out
}

struct Parser<'a> {
    tokens: Vec<Token>,
    pos: usize,
    text: &'a str,
}

impl Parser<'_> {
    fn error(&self, reason: impl Into<String>) -> VfsmError {
        VfsmError::Syntax {
            text: self.text.to_string(),
            reason: reason.into(),
        }
    }

    fn peek_word(&self) -> Option<&str> {
        match self.tokens.get(self.pos) {
            Some(Token::Word(w)) => Some(w),
            _ => None,
        }
    }

    fn expect(&mut self, t: Token, what: &str) -> Result<(), VfsmError> {
        if self.tokens.get(self.pos) == Some(&t) {
            self.pos += 1;
            Ok(())
        } else {
            Err(self.error(format!("expected {what}")))
        }
    }

    /// `or` level (loosest).
    fn alternation(&mut self) -> Result<Expr, VfsmError> {
        let mut left = self.constraint()?;
        while self.peek_word() == Some("or") {
            self.pos += 1;
            left = Expr::Or(Box::new(left), Box::new(self.constraint()?));
        }
        Ok(left)
    }

    /// `while` / `and avoid` level.
    fn constraint(&mut self) -> Result<Expr, VfsmError> {
        let mut left = self.sequence()?;
        loop {
            match self.peek_word() {
                Some("while") => {
                    self.pos += 1;
                    left = Expr::While(Box::new(left), Box::new(self.sequence()?));
                }
                Some("and") => {
                    self.pos += 1;
                    if self.peek_word() != Some("avoid") {
                        return Err(self.error("`and` must be followed by `avoid`"));
                    }
                    self.pos += 1;
                    left = Expr::Avoid(Box::new(left), Box::new(self.sequence()?));
                }
                _ => return Ok(left),
            }
        }
    }

    /// `then` level (tightest).
    fn sequence(&mut self) -> Result<Expr, VfsmError> {
        let mut left = self.term()?;
        while self.peek_word() == Some("then") {
            self.pos += 1;
            left = Expr::Then(Box::new(left), Box::new(self.term()?));
        }
        Ok(left)
    }

    fn term(&mut self) -> Result<Expr, VfsmError> {
        match self.tokens.get(self.pos).cloned() {
            Some(Token::Open) => {
                self.pos += 1;
                let e = self.alternation()?;
                self.expect(Token::Close, "`)`")?;
                Ok(e)
            }
            Some(Token::Word(verb))
                if !["then", "or", "while", "and", "avoid"].contains(&verb.as_str()) =>
            {
                self.pos += 1;
                self.expect(Token::Open, &format!("`(` after `{verb}`"))?;
                let mut args = Vec::new();
                loop {
                    match self.tokens.get(self.pos).cloned() {
                        Some(Token::Word(a)) => {
                            args.push(a);
                            self.pos += 1;
                        }
                        _ => return Err(self.error(format!("expected a role in `{verb}(...)`"))),
                    }
                    match self.tokens.get(self.pos) {
                        Some(Token::Comma) => self.pos += 1,
                        Some(Token::Close) => {
                            self.pos += 1;
                            break;
                        }
                        _ => {
                            return Err(self.error(format!("expected `,` or `)` in `{verb}(...)`")))
                        }
                    }
                }
                Ok(Expr::Call { verb, args })
            }
            _ => Err(self.error("expected a verb call or `(`")),
        }
    }
}

impl Definition {
    /// Parses `head(Roles) = body`.
    pub fn parse(text: &str) -> Result<Definition, VfsmError> {
        let Some((head, body)) = text.split_once('=') else {
            return Err(VfsmError::Syntax {
                text: text.into(),
                reason: "a definition is `verb(Roles) = body`".into(),
            });
        };
        let head = Signature::parse(head)?;
        let mut p = Parser {
            tokens: tokenize(body),
            pos: 0,
            text,
        };
        let body = p.alternation()?;
        if p.pos != p.tokens.len() {
            return Err(p.error("unexpected text after the definition"));
        }
        Ok(Definition {
            head,
            body,
            text: text.trim().to_string(),
        })
    }
}

/// Builds the composed verb of a definition from the models of the verbs it calls.
pub fn compose(
    definition: &Definition,
    models: &HashMap<String, VerbModel>,
) -> Result<VerbModel, VfsmError> {
    let mut table = PropositionTable::new();
    let machine = build(&definition.body, definition, models, &mut table)?.minimised();
    Ok(VerbModel::composed(
        definition.head.clone(),
        table,
        definition.text.clone(),
        machine,
    ))
}

fn build(
    expr: &Expr,
    def: &Definition,
    models: &HashMap<String, VerbModel>,
    table: &mut PropositionTable,
) -> Result<Machine, VfsmError> {
    let bad = |reason: String| VfsmError::BadDefinition {
        definition: def.text.clone(),
        reason,
    };
    Ok(match expr {
        Expr::Call { verb, args } => {
            let model = models
                .get(verb)
                .ok_or_else(|| VfsmError::UnknownVerb(verb.clone()))?;
            let sig = model.signature();
            if args.len() != sig.roles.len() {
                return Err(bad(format!(
                    "`{verb}` takes {} role(s) ({sig}) but is given {}",
                    sig.roles.len(),
                    args.len()
                )));
            }
            let renaming = args
                .iter()
                .map(|a| {
                    def.head
                        .role_index(a)
                        .map(|i| i as u16)
                        .ok_or_else(|| bad(format!("`{a}` is not a role of {}", def.head)))
                })
                .collect::<Result<Vec<u16>, _>>()?;
            // Re-intern every proposition of the called verb under the renaming.
            let source = model.table();
            let mut map: HashMap<u32, u32> = HashMap::new();
            for i in 0..source.len() as u32 {
                if let Some(p) = source.get(i) {
                    let renamed = Proposition {
                        predicate: p.predicate.clone(),
                        roles: p.roles.iter().map(|&r| renaming[r as usize]).collect(),
                    };
                    map.insert(i, table.intern(renamed)?);
                }
            }
            model
                .machine()
                .map_labels(|l| l.map(|i| map.get(&i).copied().unwrap_or(i)))
        }
        Expr::Then(a, b) => concatenate(
            &build(a, def, models, table)?,
            &build(b, def, models, table)?,
        ),
        Expr::Or(a, b) => alternate(
            &build(a, def, models, table)?,
            &build(b, def, models, table)?,
        ),
        Expr::While(a, b) => conjoin(
            &build(a, def, models, table)?,
            &build(b, def, models, table)?,
            false,
        ),
        Expr::Avoid(a, b) => conjoin(
            &build(a, def, models, table)?,
            &build(b, def, models, table)?,
            true,
        ),
    })
}

/// Copies `m` into `b`; `target(id, info)` either names an existing state to merge `id` into or
/// gives the info of a new state. Returns the id map.
fn embed(
    b: &mut MachineBuilder,
    m: &Machine,
    mut target: impl FnMut(StateId, StateInfo) -> Result<StateId, StateInfo>,
) -> Vec<StateId> {
    let map: Vec<StateId> = m
        .states()
        .iter()
        .enumerate()
        .map(|(id, &info)| match target(id as StateId, info) {
            Ok(existing) => existing,
            Err(info) => b.add_state(info),
        })
        .collect();
    for from in 0..m.state_count() as StateId {
        for (label, to) in m.edges_from(from) {
            b.add_edge(map[from as usize], label.clone(), map[*to as usize]);
        }
    }
    map
}

fn finish(b: MachineBuilder) -> Machine {
    // Composition keeps one start per track and edges within tracks by construction.
    b.finish()
        .unwrap_or_else(|e| unreachable!("composition: {e}"))
        .minimised()
}

/// `m1 then m2`.
pub fn concatenate(m1: &Machine, m2: &Machine) -> Machine {
    let mut b = MachineBuilder::new();
    let last_phase = m1
        .states()
        .iter()
        .filter(|s| s.track == 0)
        .map(|s| s.phase)
        .max()
        .unwrap_or(0);
    let junction = b.add_state(StateInfo {
        kind: StateKind::Stage,
        track: 0,
        phase: last_phase + 1,
        entry: true,
    });
    embed(&mut b, m1, |_, info| {
        if info.track == 0 && info.kind == StateKind::Accepting {
            Ok(junction)
        } else {
            Err(info)
        }
    });
    let shift = m1.track_count() as u16 - 1;
    let m2_start = m2.starts()[0];
    embed(&mut b, m2, |id, mut info| {
        if id == m2_start {
            return Ok(junction);
        }
        if info.track == 0 {
            info.phase += last_phase + 1;
        } else {
            info.track += shift;
        }
        Err(info)
    });
    finish(b)
}

/// `m1 or m2`.
pub fn alternate(m1: &Machine, m2: &Machine) -> Machine {
    let mut b = MachineBuilder::new();
    let map1 = embed(&mut b, m1, |_, info| Err(info));
    let start = map1[m1.starts()[0] as usize];
    let shift = m1.track_count() as u16 - 1;
    let m2_start = m2.starts()[0];
    embed(&mut b, m2, |id, mut info| {
        if id == m2_start {
            return Ok(start);
        }
        if info.track > 0 {
            info.track += shift;
        }
        Err(info)
    });
    finish(b)
}

/// `m1 while m2` (`avoid = false`) or `m1 and avoid m2` (`avoid = true`).
pub fn conjoin(m1: &Machine, m2: &Machine, avoid: bool) -> Machine {
    let mut b = MachineBuilder::new();
    embed(&mut b, m1, |_, info| Err(info));
    let shift = m1.track_count() as u16;
    embed(&mut b, m2, |_, mut info| {
        if avoid && info.track == 0 {
            // Doing the avoided verb is the violation; its own violations do not matter (the
            // former violation states are left without purpose and pruned).
            info.kind = match info.kind {
                StateKind::Accepting => StateKind::Violation,
                StateKind::Violation => StateKind::Stage,
                k => k,
            };
        }
        info.track += shift;
        Err(info)
    });
    let mut machine = finish(b);
    if avoid {
        // Only the avoided verb's main track is meant; its own constraint tracks are dropped.
        machine = drop_tracks_above(&machine, shift);
    }
    machine
}

fn drop_tracks_above(m: &Machine, last: u16) -> Machine {
    let mut b = MachineBuilder::new();
    let mut map = vec![None; m.state_count()];
    for (id, info) in m.states().iter().enumerate() {
        if info.track <= last {
            map[id] = Some(b.add_state(*info));
        }
    }
    for from in 0..m.state_count() as StateId {
        for (label, to) in m.edges_from(from) {
            if let (Some(f), Some(t)) = (map[from as usize], map[*to as usize]) {
                b.add_edge(f, label.clone(), t);
            }
        }
    }
    finish(b)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_precedence() {
        let d =
            Definition::parse("x(A,B,C) = go(A,B) then go(A,C) or go(A,C) while stay(A)").unwrap();
        match d.body {
            Expr::Or(l, r) => {
                assert!(matches!(*l, Expr::Then(..)));
                assert!(matches!(*r, Expr::While(..)));
            }
            other => panic!("{other:?}"),
        }
        assert!(Definition::parse("x(A) = go(A").is_err());
        assert!(Definition::parse("x(A) = go(A) and go(A)").is_err());
        assert!(Definition::parse("x(A) go(A)").is_err());
    }
}
