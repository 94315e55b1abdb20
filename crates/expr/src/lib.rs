//! Hash-consed expression graphs: straight-line programs over `+`, `·`, `−`, `1/x`, `√x`,
//! `cos` and `sin`.
//!
//! A [`Graph`] stores every distinct expression once, as a [`Node`] whose operands are earlier
//! nodes, so the node list is a topological order and a set of outputs is a straight-line
//! program whose intermediates are the shared nodes. Constructors simplify as they build:
//!
//! * constants fold: `2 + 3 = 5`, `2·(3·x) = 6·x`, `2 + (3 + x) = 5 + x`;
//! * neutral and absorbing elements vanish: `x + 0 = x`, `1·x = x`, `0·x = 0`, `(−1)·x = −x`;
//! * signs and constant factors move outwards: `−(−x) = x`, `(−x)·y = −(x·y)`,
//!   `(c·x)·y = c·(x·y)`, `(−x) + (−y) = −(x + y)`,
//!   `c·(−x) = (−c)·x`, and `x + (−x) = 0`, `x + x = 2·x`;
//! * commutative operands are sorted (the constant first), so `x·y` and `y·x` are one node.
//!
//! These rules only ever remove work: no constructor returns a node costing more operations
//! than the plain operation. [`Graph::eval`] runs a program over `f64` or any
//! `T: RealField + Copy` (dual numbers give derivatives), [`Graph::derivatives`] differentiates
//! forward (a directional derivative: `∂/∂x` with the seed `x ↦ 1`, or the time derivative with
//! `qⱼ ↦ q̇ⱼ`), and [`Graph::count`] counts the operations of a program, every shared node once.

use std::collections::HashMap;
use std::collections::hash_map::Entry;
use std::fmt;

use nalgebra::RealField;
use rustc_hash::FxHashMap;

/// A node of a [`Graph`]: an index into its node list.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Id(u32);

impl Id {
    /// The position of the node in the graph's topological order.
    pub fn index(self) -> usize {
        self.0 as usize
    }
}

/// One expression, its operands earlier nodes of the same graph.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Node {
    /// A constant, stored by its bits (`−0` is stored as `0`).
    Num(u64),
    /// The `k`-th symbol of the graph ([`Graph::symbol_name`]).
    Sym(u32),
    /// `cos a`.
    Cos(Id),
    /// `sin a`.
    Sin(Id),
    /// `a + b`: a constant `a` first, else `a < b`.
    Add(Id, Id),
    /// `a · b`: a constant `a` first, else `a ≤ b`.
    Mul(Id, Id),
    /// `−a`.
    Neg(Id),
    /// `1/a` (the pivots of a factorization, articulated inertias).
    Recip(Id),
    /// `√a`, the non-negative square root (a distance `‖d‖ = √(d·d)`, a muscle path's
    /// length); [`Graph::eval`] refuses a negative argument.
    Sqrt(Id),
}

/// Operation counts of a program, every node counted once however often it is used.
///
/// A subtraction `a − b` is built as `a + (−b)`; it counts as one addition and one negation
/// (a compiler fuses them). [`OpCount::total`] is the figure to compare with another system's
/// operation count (SymPy's `count_ops` counts a subtraction as one operation too, and a power
/// `x²` as one where this graph has one multiplication).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct OpCount {
    /// Additions and subtractions.
    pub adds: usize,
    /// Multiplications (by constants included).
    pub muls: usize,
    /// Negations.
    pub negs: usize,
    /// Cosines and sines.
    pub trig: usize,
    /// Reciprocals `1/x`.
    pub divs: usize,
    /// Square roots `√x`.
    pub roots: usize,
}

impl OpCount {
    /// `adds + muls + negs + trig + divs + roots`.
    pub fn total(&self) -> usize {
        self.adds + self.muls + self.negs + self.trig + self.divs + self.roots
    }
}

impl fmt::Display for OpCount {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let plural =
            |n: usize, one: &str, many: &str| format!("{n} {}", if n == 1 { one } else { many });
        write!(
            f,
            "{} ({}, {}, {}, {} cos/sin",
            plural(self.total(), "operation", "operations"),
            plural(self.adds, "addition", "additions"),
            plural(self.muls, "multiplication", "multiplications"),
            plural(self.negs, "negation", "negations"),
            self.trig
        )?;
        if self.divs > 0 {
            write!(f, ", {}", plural(self.divs, "reciprocal", "reciprocals"))?;
        }
        if self.roots > 0 {
            write!(f, ", {}", plural(self.roots, "square root", "square roots"))?;
        }
        f.write_str(")")
    }
}

/// An error of [`Graph::eval`].
#[derive(Clone, Debug, PartialEq)]
pub enum EvalError {
    /// `values` holds fewer entries than the graph has symbols.
    MissingSymbols {
        /// Symbols of the graph.
        expected: usize,
        /// Values given.
        got: usize,
    },
    /// A square root of a negative number: node `node` is `√a` with `a = value < 0` at the
    /// given values.
    NegativeRoot {
        /// The `√a` node.
        node: Id,
        /// The value of `a`.
        value: f64,
    },
}

impl fmt::Display for EvalError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            EvalError::MissingSymbols { expected, got } => write!(
                f,
                "the graph has {expected} symbols but {got} values were given"
            ),
            EvalError::NegativeRoot { node, value } => write!(
                f,
                "node {} takes the square root of a negative number, {value}",
                node.index()
            ),
        }
    }
}

impl std::error::Error for EvalError {}

/// A hash-consed expression graph (see the [crate documentation](crate)).
#[derive(Clone, Debug, Default)]
pub struct Graph {
    nodes: Vec<Node>,
    /// Node → its id, hashed with FxHash: node keys are a few machine words built by the
    /// program itself (no untrusted keys to flood), and graph building hashes every node.
    index: FxHashMap<Node, Id>,
    symbols: Vec<String>,
    non_finite: bool,
    /// See [`Graph::keep_constant_factors`].
    keep_factors: bool,
}

fn bits(x: f64) -> u64 {
    if x == 0.0 { 0 } else { x.to_bits() }
}

impl Graph {
    /// An empty graph.
    pub fn new() -> Graph {
        Graph::default()
    }

    /// From now on, keep a constant factor where it is: `(c·x)·y` stays a product of the node
    /// `c·x` and `y` (the default moves it outwards, `c·(x·y)`, so that equal products meet),
    /// and `−(c·x)` stays a negation of it. When `c·x` is a shared intermediate used in several
    /// products (a gravity or a length times a sine, say), this spends one multiplication by
    /// `c` in all rather than one per product.
    pub fn keep_constant_factors(&mut self, keep: bool) {
        self.keep_factors = keep;
    }

    /// Number of nodes.
    pub fn len(&self) -> usize {
        self.nodes.len()
    }

    /// Whether the graph holds no node.
    pub fn is_empty(&self) -> bool {
        self.nodes.is_empty()
    }

    /// The node `id`.
    pub fn node(&self, id: Id) -> Node {
        self.nodes[id.index()]
    }

    /// The value of `id` if it is a constant.
    pub fn as_num(&self, id: Id) -> Option<f64> {
        match self.node(id) {
            Node::Num(b) => Some(f64::from_bits(b)),
            _ => None,
        }
    }

    /// Whether `id` is the constant `x`.
    pub fn is_num(&self, id: Id, x: f64) -> bool {
        self.as_num(id) == Some(x)
    }

    /// The symbol index of `id` if it is a symbol.
    pub fn as_symbol(&self, id: Id) -> Option<usize> {
        match self.node(id) {
            Node::Sym(k) => Some(k as usize),
            _ => None,
        }
    }

    /// Number of symbols.
    pub fn symbol_count(&self) -> usize {
        self.symbols.len()
    }

    /// The name of symbol `k`.
    pub fn symbol_name(&self, k: usize) -> &str {
        &self.symbols[k]
    }

    fn intern(&mut self, node: Node) -> Id {
        let next = self.nodes.len();
        match self.index.entry(node) {
            Entry::Occupied(e) => *e.get(),
            Entry::Vacant(e) => {
                let id = Id(u32::try_from(next).expect("fewer than 2³² nodes"));
                self.nodes.push(node);
                *e.insert(id)
            }
        }
    }

    /// A new symbol named `name`, numbered in the order of creation (the order of the values
    /// given to [`Graph::eval`]).
    pub fn symbol(&mut self, name: &str) -> Id {
        let k = u32::try_from(self.symbols.len()).expect("fewer than 2³² symbols");
        self.symbols.push(name.to_string());
        self.intern(Node::Sym(k))
    }

    /// The constant `x`. A non-finite `x` (a folded constant that overflowed) is kept, and
    /// recorded: see [`Graph::has_non_finite`].
    pub fn num(&mut self, x: f64) -> Id {
        if !x.is_finite() {
            self.non_finite = true;
        }
        self.intern(Node::Num(bits(x)))
    }

    /// Whether a constant of the graph is infinite or NaN (constant folding overflowed).
    pub fn has_non_finite(&self) -> bool {
        self.non_finite
    }

    /// `0`.
    pub fn zero(&mut self) -> Id {
        self.num(0.0)
    }

    /// `1`.
    pub fn one(&mut self) -> Id {
        self.num(1.0)
    }

    /// `−a`.
    pub fn neg(&mut self, a: Id) -> Id {
        match self.node(a) {
            Node::Num(b) => self.num(-f64::from_bits(b)),
            Node::Neg(x) => x,
            Node::Mul(c, x) if self.as_num(c).is_some() && !self.keep_factors => {
                let c = self.as_num(c).expect("checked");
                let nc = self.num(-c);
                self.mul(nc, x)
            }
            _ => self.intern(Node::Neg(a)),
        }
    }

    /// `a + b`.
    pub fn add(&mut self, a: Id, b: Id) -> Id {
        match (self.as_num(a), self.as_num(b)) {
            (Some(x), Some(y)) => return self.num(x + y),
            (Some(0.0), None) => return b,
            (None, Some(0.0)) => return a,
            (Some(x), None) => return self.add_constant(x, b),
            (None, Some(y)) => return self.add_constant(y, a),
            (None, None) => {}
        }
        if a == b {
            let two = self.num(2.0);
            return self.mul(two, a);
        }
        match (self.node(a), self.node(b)) {
            (Node::Neg(x), _) if x == b => return self.zero(),
            (_, Node::Neg(y)) if y == a => return self.zero(),
            (Node::Neg(x), Node::Neg(y)) => {
                let s = self.add(x, y);
                return self.neg(s);
            }
            _ => {}
        }
        let (a, b) = if a <= b { (a, b) } else { (b, a) };
        self.intern(Node::Add(a, b))
    }

    /// `c + x` for a nonzero constant `c` and a non-constant `x`.
    fn add_constant(&mut self, c: f64, x: Id) -> Id {
        if let Node::Add(d, y) = self.node(x)
            && let Some(d) = self.as_num(d)
        {
            let s = self.num(c + d);
            return self.add(s, y);
        }
        let c = self.num(c);
        self.intern(Node::Add(c, x))
    }

    /// `a − b = a + (−b)`.
    pub fn sub(&mut self, a: Id, b: Id) -> Id {
        let nb = self.neg(b);
        self.add(a, nb)
    }

    /// `a · b`.
    pub fn mul(&mut self, a: Id, b: Id) -> Id {
        match (self.as_num(a), self.as_num(b)) {
            (Some(x), Some(y)) => return self.num(x * y),
            (Some(x), None) => return self.mul_constant(x, b),
            (None, Some(y)) => return self.mul_constant(y, a),
            (None, None) => {}
        }
        match (self.node(a), self.node(b)) {
            (Node::Mul(c, _), _) | (_, Node::Mul(c, _))
                if self.keep_factors && self.as_num(c).is_some() =>
            {
                let (a, b) = if a <= b { (a, b) } else { (b, a) };
                self.intern(Node::Mul(a, b))
            }
            (Node::Mul(c, x), _) if self.as_num(c).is_some() => {
                let c = self.as_num(c).expect("checked");
                let p = self.mul(x, b);
                self.mul_constant(c, p)
            }
            (_, Node::Mul(c, y)) if self.as_num(c).is_some() => {
                let c = self.as_num(c).expect("checked");
                let p = self.mul(a, y);
                self.mul_constant(c, p)
            }
            (Node::Neg(x), _) => {
                let p = self.mul(x, b);
                self.neg(p)
            }
            (_, Node::Neg(y)) => {
                let p = self.mul(a, y);
                self.neg(p)
            }
            _ => {
                let (a, b) = if a <= b { (a, b) } else { (b, a) };
                self.intern(Node::Mul(a, b))
            }
        }
    }

    /// `c · x` for a constant `c` and a non-constant `x`.
    fn mul_constant(&mut self, c: f64, x: Id) -> Id {
        if c == 0.0 {
            return self.zero();
        }
        if c == 1.0 {
            return x;
        }
        if c == -1.0 {
            return self.neg(x);
        }
        match self.node(x) {
            Node::Neg(y) => self.mul_constant(-c, y),
            Node::Mul(d, y) if self.as_num(d).is_some() => {
                let d = self.as_num(d).expect("checked");
                self.mul_constant(c * d, y)
            }
            _ => {
                let c = self.num(c);
                self.intern(Node::Mul(c, x))
            }
        }
    }

    /// `cos a` (folded for a constant `a`).
    pub fn cos(&mut self, a: Id) -> Id {
        match self.as_num(a) {
            Some(x) => self.num(x.cos()),
            None => match self.node(a) {
                Node::Neg(x) => self.cos(x),
                _ => self.intern(Node::Cos(a)),
            },
        }
    }

    /// `sin a` (folded for a constant `a`).
    pub fn sin(&mut self, a: Id) -> Id {
        match self.as_num(a) {
            Some(x) => self.num(x.sin()),
            None => match self.node(a) {
                Node::Neg(x) => {
                    let s = self.sin(x);
                    self.neg(s)
                }
                _ => self.intern(Node::Sin(a)),
            },
        }
    }

    /// `1/a` (folded for a constant `a`; `1/(1/x) = x`, `1/(−x) = −(1/x)`).
    pub fn recip(&mut self, a: Id) -> Id {
        match self.node(a) {
            Node::Num(b) => self.num(1.0 / f64::from_bits(b)),
            Node::Recip(x) => x,
            Node::Neg(x) => {
                let r = self.recip(x);
                self.neg(r)
            }
            _ => self.intern(Node::Recip(a)),
        }
    }

    /// `√a` (folded for a constant `a ≥ 0`; a negative constant is kept as a node, so that
    /// [`Graph::eval`] reports it rather than folding it into a NaN).
    pub fn sqrt(&mut self, a: Id) -> Id {
        match self.as_num(a) {
            Some(x) if x >= 0.0 => self.num(x.sqrt()),
            _ => self.intern(Node::Sqrt(a)),
        }
    }

    /// `Σ terms` (0 for none).
    pub fn sum(&mut self, terms: &[Id]) -> Id {
        let mut s = self.zero();
        for t in terms {
            s = self.add(s, *t);
        }
        s
    }

    /// The operands of `id` (none for constants and symbols).
    pub fn operands(&self, id: Id) -> impl Iterator<Item = Id> {
        let (a, b) = match self.node(id) {
            Node::Num(_) | Node::Sym(_) => (None, None),
            Node::Cos(a) | Node::Sin(a) | Node::Neg(a) | Node::Recip(a) | Node::Sqrt(a) => {
                (Some(a), None)
            }
            Node::Add(a, b) | Node::Mul(a, b) => (Some(a), Some(b)),
        };
        a.into_iter().chain(b)
    }

    /// Which nodes the outputs need, indexed by node: every output and, transitively, its
    /// operands.
    pub fn needed(&self, outputs: &[Id]) -> Vec<bool> {
        let top = outputs.iter().map(|o| o.index() + 1).max().unwrap_or(0);
        let mut need = vec![false; top];
        for o in outputs {
            need[o.index()] = true;
        }
        for i in (0..top).rev() {
            if need[i] {
                for op in self.operands(Id(i as u32)) {
                    need[op.index()] = true;
                }
            }
        }
        need
    }

    /// The nodes the outputs need, in topological order (operands first): the straight-line
    /// program computing them.
    pub fn program(&self, outputs: &[Id]) -> Vec<Id> {
        self.needed(outputs)
            .iter()
            .enumerate()
            .filter(|(_, n)| **n)
            .map(|(i, _)| Id(i as u32))
            .collect()
    }

    /// How often each node of `program` is an operand of another node of it, or an output
    /// (a node used twice or more is a shared intermediate).
    pub fn uses(&self, outputs: &[Id]) -> HashMap<Id, usize> {
        let mut uses = HashMap::new();
        for id in self.program(outputs) {
            for op in self.operands(id) {
                *uses.entry(op).or_insert(0) += 1;
            }
        }
        for o in outputs {
            *uses.entry(*o).or_insert(0) += 1;
        }
        uses
    }

    /// The operations of the program computing `outputs`, every node once.
    pub fn count(&self, outputs: &[Id]) -> OpCount {
        let mut c = OpCount::default();
        for id in self.program(outputs) {
            match self.node(id) {
                Node::Num(_) | Node::Sym(_) => {}
                Node::Cos(_) | Node::Sin(_) => c.trig += 1,
                Node::Add(..) => c.adds += 1,
                Node::Mul(..) => c.muls += 1,
                Node::Neg(_) => c.negs += 1,
                Node::Recip(_) => c.divs += 1,
                Node::Sqrt(_) => c.roots += 1,
            }
        }
        c
    }

    /// The values of `outputs` with symbol `k` set to `values[k]`, in any real field (`f64`,
    /// dual numbers, …), by one sweep over the needed nodes in topological order.
    ///
    /// # Errors
    ///
    /// Fewer values than symbols, or a square root of a negative number (named by its node,
    /// rather than a NaN in the outputs).
    pub fn eval<T: RealField + Copy>(
        &self,
        outputs: &[Id],
        values: &[T],
    ) -> Result<Vec<T>, EvalError> {
        if values.len() < self.symbols.len() {
            return Err(EvalError::MissingSymbols {
                expected: self.symbols.len(),
                got: values.len(),
            });
        }
        let need = self.needed(outputs);
        let mut v: Vec<T> = vec![T::zero(); need.len()];
        for (i, _) in need.iter().enumerate().filter(|(_, n)| **n) {
            v[i] = match self.nodes[i] {
                Node::Num(b) => nalgebra::convert(f64::from_bits(b)),
                Node::Sym(k) => values[k as usize],
                // The runtime's sine and cosine (for `f64` not the system library's, though
                // within 1 ulp of it): the bits generated and run-time compiled code compute.
                Node::Cos(a) => armdyn_runtime::trig::cos_of(v[a.index()]),
                Node::Sin(a) => armdyn_runtime::trig::sin_of(v[a.index()]),
                Node::Add(a, b) => v[a.index()] + v[b.index()],
                Node::Mul(a, b) => v[a.index()] * v[b.index()],
                Node::Neg(a) => -v[a.index()],
                Node::Recip(a) => T::one() / v[a.index()],
                Node::Sqrt(a) => {
                    let x = v[a.index()];
                    if x < T::zero() {
                        return Err(EvalError::NegativeRoot {
                            node: Id(i as u32),
                            value: nalgebra::try_convert::<T, f64>(x).unwrap_or(f64::NAN),
                        });
                    }
                    x.sqrt()
                }
            };
        }
        Ok(outputs.iter().map(|o| v[o.index()]).collect())
    }

    /// The directional derivatives `Σₖ seedₖ · ∂output/∂xₖ` of `outputs`, where `seeds` maps
    /// symbols `xₖ` (as nodes) to the nodes `seedₖ` and every other symbol has derivative 0:
    /// `∂/∂x` with the seed `x ↦ 1`, `d/dt` with `qⱼ ↦ q̇ⱼ`. Forward, by the rules
    /// `d(a + b) = da + db`, `d(a·b) = da·b + a·db`, `d(−a) = −da`, `d cos a = −sin a · da`,
    /// `d sin a = cos a · da`, `d(1/a) = −(1/a)² da`, `d√a = ½ (1/√a) da`, over the needed nodes in topological order; the results are new
    /// nodes of the same graph, sharing with everything built before.
    pub fn derivatives(&mut self, outputs: &[Id], seeds: &HashMap<Id, Id>) -> Vec<Id> {
        let need = self.needed(outputs);
        let zero = self.zero();
        let mut d: Vec<Id> = vec![zero; need.len()];
        for i in (0..need.len()).filter(|i| need[*i]) {
            let id = Id(i as u32);
            d[i] = match self.nodes[i] {
                Node::Num(_) => zero,
                Node::Sym(_) => seeds.get(&id).copied().unwrap_or(zero),
                Node::Cos(a) => {
                    let s = self.sin(a);
                    let p = self.mul(s, d[a.index()]);
                    self.neg(p)
                }
                Node::Sin(a) => {
                    let c = self.cos(a);
                    self.mul(c, d[a.index()])
                }
                Node::Add(a, b) => self.add(d[a.index()], d[b.index()]),
                Node::Mul(a, b) => {
                    let x = self.mul(d[a.index()], b);
                    let y = self.mul(a, d[b.index()]);
                    self.add(x, y)
                }
                Node::Neg(a) => self.neg(d[a.index()]),
                Node::Recip(a) => {
                    let r2 = self.mul(id, id);
                    let p = self.mul(r2, d[a.index()]);
                    self.neg(p)
                }
                Node::Sqrt(a) if self.is_num(d[a.index()], 0.0) => zero,
                Node::Sqrt(a) => {
                    let half = self.num(0.5);
                    let r = self.recip(id);
                    let p = self.mul(r, d[a.index()]);
                    self.mul(half, p)
                }
            };
        }
        outputs.iter().map(|o| d[o.index()]).collect()
    }

    /// `∂output/∂x` for every output, `x` a symbol node.
    pub fn partials(&mut self, outputs: &[Id], x: Id) -> Vec<Id> {
        let one = self.one();
        self.derivatives(outputs, &HashMap::from([(x, one)]))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn constructors_simplify_and_share() {
        let mut g = Graph::new();
        let x = g.symbol("x");
        let y = g.symbol("y");
        let zero = g.zero();
        let one = g.one();
        assert_eq!(g.mul(zero, x), zero);
        assert_eq!(g.mul(one, x), x);
        assert_eq!(g.add(x, zero), x);
        let nx = g.neg(x);
        assert_eq!(g.neg(nx), x);
        assert_eq!(g.add(x, nx), zero);
        let (a, b) = (g.mul(x, y), g.mul(y, x));
        assert_eq!(a, b);
        let (two, three) = (g.num(2.0), g.num(3.0));
        let t = g.mul(three, x);
        let six_x = g.mul(two, t);
        assert_eq!(six_x, {
            let six = g.num(6.0);
            g.mul(six, x)
        });
        let s = g.add(three, x);
        let five_x = g.add(two, s);
        assert_eq!(g.node(five_x), {
            let five = g.num(5.0);
            Node::Add(five, x)
        });
        let five = g.add(two, three);
        assert_eq!(g.as_num(five), Some(5.0));
        let m1 = g.num(-1.0);
        assert_eq!(g.mul(m1, x), nx);
        // (−x)·y = −(x·y), shared with x·y.
        let nxy = g.mul(nx, y);
        assert_eq!(g.node(nxy), Node::Neg(a));
        // −0 is 0.
        assert_eq!(g.num(-0.0), zero);
    }

    #[test]
    fn kept_constant_factors_are_shared() {
        // g·s used by two products and negated: (g·s)·a, (g·s)·b, −(g·s). Moved outwards that
        // is g·(s·a), g·(s·b) and (−g)·s, five multiplications; kept, three.
        for (keep, muls) in [(false, 5), (true, 3)] {
            let mut g = Graph::new();
            g.keep_constant_factors(keep);
            let (s, a, b) = (g.symbol("s"), g.symbol("a"), g.symbol("b"));
            let c = g.num(9.81);
            let gs = g.mul(c, s);
            let (p, q) = (g.mul(gs, a), g.mul(b, gs));
            let nq = g.neg(gs);
            let outputs = [p, q, nq];
            assert_eq!(g.count(&outputs).muls, muls, "keep = {keep}");
            let v: Vec<f64> = g.eval(&outputs, &[0.3, 1.5, -2.0]).unwrap();
            let want = [9.81 * 0.3 * 1.5, 9.81 * 0.3 * -2.0, -9.81 * 0.3];
            for (v, w) in v.iter().zip(want) {
                assert!((v - w).abs() < 1e-14, "keep = {keep}: {v} against {w}");
            }
        }
    }

    #[test]
    fn reciprocals_fold_evaluate_and_differentiate() {
        let mut g = Graph::new();
        let x = g.symbol("x");
        let four = g.num(4.0);
        let quarter = g.recip(four);
        assert_eq!(g.as_num(quarter), Some(0.25));
        let r = g.recip(x);
        assert_eq!(g.recip(r), x);
        let nx = g.neg(x);
        let rn = g.recip(nx);
        assert_eq!(g.node(rn), Node::Neg(r));
        // e = sin(x)/x: de/dx = cos(x)/x − sin(x)/x².
        let sx = g.sin(x);
        let e = g.mul(sx, r);
        let de = g.partials(&[e], x)[0];
        let xv: f64 = 0.8;
        let v = g.eval(&[e, de], &[xv]).unwrap();
        assert!((v[0] - xv.sin() / xv).abs() < 1e-15);
        assert!((v[1] - (xv.cos() / xv - xv.sin() / (xv * xv))).abs() < 1e-15);
        assert_eq!(g.count(&[e]).divs, 1);
        assert_eq!(g.count(&[e]).total(), 3);
        assert!(g.count(&[e]).to_string().ends_with("1 reciprocal)"));
    }

    #[test]
    fn square_roots_fold_evaluate_differentiate_and_refuse_negative_arguments() {
        use num_dual::Dual64;
        let mut g = Graph::new();
        let x = g.symbol("x");
        let y = g.symbol("y");
        let nine = g.num(9.0);
        let three = g.sqrt(nine);
        assert_eq!(g.as_num(three), Some(3.0));
        // A negative constant is kept, to be reported when evaluated.
        let m = g.num(-4.0);
        let bad = g.sqrt(m);
        assert!(matches!(g.node(bad), Node::Sqrt(_)));
        assert_eq!(
            g.eval(&[bad], &[0.0, 0.0]),
            Err(EvalError::NegativeRoot {
                node: bad,
                value: -4.0
            })
        );
        // The distance d = √(x² + y²): ∂d/∂x = x/d, ∂²d/∂x² = y²/d³.
        let xx = g.mul(x, x);
        let yy = g.mul(y, y);
        let s = g.add(xx, yy);
        let d = g.sqrt(s);
        let dx = g.partials(&[d], x)[0];
        let dxx = g.partials(&[dx], x)[0];
        let (xv, yv): (f64, f64) = (0.3, -0.4);
        let v = g.eval(&[d, dx, dxx], &[xv, yv]).unwrap();
        assert!((v[0] - 0.5).abs() < 1e-15);
        assert!((v[1] - xv / 0.5).abs() < 1e-15);
        assert!((v[2] - yv * yv / 0.125).abs() < 1e-14);
        let dual = g
            .eval(&[d], &[Dual64::new(xv, 1.0), Dual64::new(yv, 0.0)])
            .unwrap()[0];
        assert!((dual.eps - v[1]).abs() < 1e-15);
        // A root whose argument does not depend on the seed has derivative exactly 0.
        let sy = g.sqrt(yy);
        assert_eq!(g.partials(&[sy], x)[0], g.zero());
        // x − 1 < 0 at x = 0.5: the located error, not a NaN.
        let one = g.one();
        let xm1 = g.sub(x, one);
        let r = g.sqrt(xm1);
        let e = g.add(r, x);
        match g.eval(&[e], &[0.5, 0.0]) {
            Err(EvalError::NegativeRoot { node, value }) => {
                assert_eq!(node, r);
                assert_eq!(value, -0.5);
            }
            other => panic!("{other:?}"),
        }
        let c = g.count(&[d]);
        assert_eq!((c.roots, c.total()), (1, 4));
        assert!(c.to_string().ends_with("1 square root)"), "{c}");
    }

    #[test]
    fn evaluation_and_counts() {
        let mut g = Graph::new();
        let x = g.symbol("x");
        let y = g.symbol("y");
        // e = (x·y + cos x)·(x·y) − sin y: x·y shared.
        let xy = g.mul(x, y);
        let cx = g.cos(x);
        let s = g.add(xy, cx);
        let p = g.mul(s, xy);
        let sy = g.sin(y);
        let e = g.sub(p, sy);
        let v = g.eval(&[e], &[0.7, -1.3]).unwrap()[0];
        let (xv, yv): (f64, f64) = (0.7, -1.3);
        let expected = (xv * yv + xv.cos()) * xv * yv - yv.sin();
        assert!((v - expected).abs() < 1e-15);
        let c = g.count(&[e]);
        assert_eq!(
            c,
            OpCount {
                adds: 2,
                muls: 2,
                negs: 1,
                trig: 2,
                divs: 0,
                roots: 0,
            }
        );
        assert_eq!(c.total(), 7);
        assert_eq!(
            g.eval(&[e], &[1.0]),
            Err(EvalError::MissingSymbols {
                expected: 2,
                got: 1
            })
        );
    }

    #[test]
    fn derivatives_match_dual_numbers() {
        use num_dual::Dual64;
        let mut g = Graph::new();
        let x = g.symbol("x");
        let y = g.symbol("y");
        // f = sin(x·y)·cos(x) + 3·x·x − y.
        let xy = g.mul(x, y);
        let s = g.sin(xy);
        let c = g.cos(x);
        let a = g.mul(s, c);
        let xx = g.mul(x, x);
        let three = g.num(3.0);
        let b = g.mul(three, xx);
        let ab = g.add(a, b);
        let f = g.sub(ab, y);
        let dfdx = g.partials(&[f], x)[0];
        let dfdy = g.partials(&[f], y)[0];
        let (xv, yv) = (0.4, 1.7);
        let values = [xv, yv];
        let dx = g.eval(&[dfdx], &values).unwrap()[0];
        let dy = g.eval(&[dfdy], &values).unwrap()[0];
        let fx = g
            .eval(&[f], &[Dual64::new(xv, 1.0), Dual64::new(yv, 0.0)])
            .unwrap()[0];
        let fy = g
            .eval(&[f], &[Dual64::new(xv, 0.0), Dual64::new(yv, 1.0)])
            .unwrap()[0];
        assert!((dx - fx.eps).abs() < 1e-14, "{dx} vs {}", fx.eps);
        assert!((dy - fy.eps).abs() < 1e-14, "{dy} vs {}", fy.eps);
        // The closed forms.
        let ex = yv * (xv * yv).cos() * xv.cos() - (xv * yv).sin() * xv.sin() + 6.0 * xv;
        let ey = xv * (xv * yv).cos() * xv.cos() - 1.0;
        assert!((dx - ex).abs() < 1e-14 && (dy - ey).abs() < 1e-14);
        // A time derivative: x = x(t) with ẋ = v.
        let v = g.symbol("v");
        let dfdt = g.derivatives(&[f], &HashMap::from([(x, v)]))[0];
        let dt = g.eval(&[dfdt], &[xv, yv, 2.5]).unwrap()[0];
        assert!((dt - 2.5 * ex).abs() < 1e-13);
    }

    #[test]
    fn program_is_topological_and_counts_shared_nodes_once() {
        let mut g = Graph::new();
        let x = g.symbol("x");
        let cx = g.cos(x);
        let sq = g.mul(cx, cx);
        let four = g.mul(sq, sq);
        let program = g.program(&[four]);
        assert_eq!(program, vec![x, cx, sq, four]);
        assert_eq!(g.count(&[four, sq]).muls, 2);
        assert_eq!(g.uses(&[four])[&sq], 2);
    }
}
