//! The graph compiler: straight-line programs of an [`armdyn_expr::Graph`] as native functions.
//!
//! Each [`FunctionSpec`] is the program of its outputs ([`Graph::program`]) translated node by
//! node into Cranelift IR, in an order that mirrors generated code: the arguments of every sine
//! and cosine the function needs first, then all those sines and cosines in one call of the
//! runtime's vector routine (`armdyn_runtime::trig::sin_cos_array`, as generated code's
//! `trig::sin_cos_of`; per node, with one `sin_cos` per argument needing both, in the rare
//! function where an argument itself contains a sine), then the rest of the program in the
//! graph's topological order. Constants are materialized where they are used, symbols are
//! loaded from their input slice at their first use, a negation that only feeds additions
//! becomes a subtraction (`a + (−b) = a − b`, exact in floating point), and every output is
//! stored as soon as its node is computed. The operations are the graph's, in the graph's
//! order, with no reassociation and no fused multiply–add, so a compiled function returns what
//! [`Graph::eval`] returns, to the bit: the interpreter's sine and cosine are the same routine
//! (it gives every angle the same bits whether computed alone or with others).

use std::collections::HashMap;
use std::fmt;
use std::ops::Range;
use std::time::{Duration, Instant};

use armdyn_expr::{Graph, Id, Node};
use armdyn_runtime::trig;
use cranelift_codegen::Context;
use cranelift_codegen::control::ControlPlane;
use cranelift_codegen::ir::{
    AbiParam, ConstantData, FuncRef, Function, InstBuilder, MemFlagsData, Signature, StackSlot,
    StackSlotData, StackSlotKind, UserFuncName, Value, types,
};
use cranelift_codegen::settings::{self, Configurable};
use cranelift_frontend::{FunctionBuilder, FunctionBuilderContext};
use cranelift_jit::{JITBuilder, JITModule};
use cranelift_module::{Linkage, Module, ModuleReloc, default_libcall_names};

/// Most input slices a compiled function takes (the spatial arms use four: parameters, `q`,
/// `q̇`, `q̈`).
pub const MAX_INPUTS: usize = 4;

/// The machine signature of every compiled function: one pointer per input slice (null for
/// the slices a program does not have) and the output pointer.
type RawFn = unsafe extern "C" fn(*const f64, *const f64, *const f64, *const f64, *mut f64);

/// The machine signature of a two-state function ([`Lanes::Two`]): [`RawFn`]'s arguments for
/// the first state, then for the second.
type RawFn2 = unsafe extern "C" fn(
    *const f64,
    *const f64,
    *const f64,
    *const f64,
    *mut f64,
    *const f64,
    *const f64,
    *const f64,
    *const f64,
    *mut f64,
);

/// A compiled function's entry.
#[derive(Clone, Copy, Debug)]
enum Entry {
    One(RawFn),
    Two(RawFn2),
}

/// How fast Cranelift compiles, for [`CompileError::TooLarge`]'s estimate: nanoseconds per
/// program node in a release build (about 5 µs of processor time per
/// node measured on the UR5 and the Panda on a loaded machine).
const NANOS_PER_NODE: u64 = 5_000;

/// How hard the code generator works.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum OptLevel {
    /// Cranelift's `none` (the default): the quickest compilation, and on these graphs the
    /// faster code too (they hold no common subexpression left to find, and `speed`'s merged
    /// constants stay live across the whole function: measured 1.2× against 1.45× the
    /// generated code's time for the UR5's and the Panda's τ).
    #[default]
    None,
    /// Cranelift's `speed`.
    Speed,
}

/// Options of [`compile`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct CompileOptions {
    /// The largest total number of program nodes (every function's, each shared node once per
    /// function) that is compiled; larger programs are refused before any work with an
    /// estimate of the time they would take.
    pub max_nodes: usize,
    /// The code generator's optimization level.
    pub opt_level: OptLevel,
    /// Threads that generate machine code, each function on one of them (0: as many as the
    /// machine has cores).
    pub threads: usize,
    /// How many states each compiled function evaluates per call.
    pub lanes: Lanes,
}

/// How many states a compiled function evaluates per call.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Lanes {
    /// One state per call ([`Program::call`], [`Program::call_unchecked`]).
    #[default]
    One,
    /// Two states per call, each operation on a pair of `f64` (one SSE2 / NEON instruction
    /// for both), each state with its own input and output pointers
    /// ([`Program::call_pair_unchecked`]). Every lane is the same IEEE operation as the
    /// one-state code (no fused multiply–add, sines and cosines by the same library calls,
    /// one per lane), so each state gets the one-state code's bits, in about half the time per
    /// state where arithmetic dominates.
    Two,
}

impl Default for CompileOptions {
    /// At most 400 000 nodes (about two seconds of compilation), [`OptLevel::None`], one
    /// code generation thread per core, one state per call.
    fn default() -> Self {
        CompileOptions {
            max_nodes: 400_000,
            opt_level: OptLevel::None,
            threads: 0,
            lanes: Lanes::One,
        }
    }
}

/// One function to compile: a name (for messages) and the nodes of its outputs, in the order
/// they are written to the output slice (a node may appear more than once).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct FunctionSpec {
    /// The function's name.
    pub name: String,
    /// Output `k` of the function is node `outputs[k]`.
    pub outputs: Vec<Id>,
}

/// Why [`compile`] refused or failed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum CompileError {
    /// The programs are larger than [`CompileOptions::max_nodes`].
    #[error(
        "the functions hold {nodes} operations, more than the limit of {limit}; compiling them \
         would take about {} ms (raise the node limit to compile them anyway)",
        estimated.as_millis()
    )]
    TooLarge {
        /// Program nodes of all functions together.
        nodes: usize,
        /// The limit.
        limit: usize,
        /// The estimated compile time.
        estimated: Duration,
    },
    /// An output names a node the graph does not have.
    #[error("function `{function}`: output {output} is node {node}, but the graph has {len} nodes")]
    UnknownNode {
        /// The function.
        function: String,
        /// The output's position.
        output: usize,
        /// The node's index.
        node: usize,
        /// Nodes of the graph.
        len: usize,
    },
    /// The input slices do not cover the graph's symbols exactly once.
    #[error("input slices: {0}")]
    Inputs(String),
    /// The host machine is not one the code generator supports.
    #[error("this machine is not supported by the code generator: {0}")]
    UnsupportedHost(String),
    /// Cranelift refused a setting, a function or the final link.
    #[error("code generation failed in {stage}: {message}")]
    Backend {
        /// What was being done.
        stage: String,
        /// Cranelift's message.
        message: String,
    },
}

fn backend(stage: impl Into<String>, e: impl fmt::Display) -> CompileError {
    CompileError::Backend {
        stage: stage.into(),
        message: e.to_string(),
    }
}

/// Why [`Program::call`] refused its arguments.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum CallError {
    /// No function has this index.
    #[error("no function {index}: the program has {len}")]
    NoFunction {
        /// The index asked for.
        index: usize,
        /// Functions of the program.
        len: usize,
    },
    /// The number of input slices differs from the program's.
    #[error("{expected} input slices are needed, got {got}")]
    InputCount {
        /// Slices of the program.
        expected: usize,
        /// Slices given.
        got: usize,
    },
    /// An input slice of the wrong length.
    #[error("input slice {slice} must hold {expected} values, got {got}")]
    InputLength {
        /// The slice's position.
        slice: usize,
        /// Its length in the program.
        expected: usize,
        /// The length given.
        got: usize,
    },
    /// [`Program::call`] on a program compiled for two states per call.
    #[error("the program evaluates two states per call (Lanes::Two); call it with call_pair")]
    TwoLanes,
    /// An output slice of the wrong length.
    #[error("function `{function}` writes {expected} values, the output slice holds {got}")]
    OutputLength {
        /// The function.
        function: String,
        /// Its outputs.
        expected: usize,
        /// The length given.
        got: usize,
    },
}

/// The `sin` the compiled code calls: the runtime's (`armdyn_runtime::trig`, within 1 ulp of
/// the platform's libm; the interpreter `Graph::eval` and generated code use the same).
extern "C" fn jit_sin(x: f64) -> f64 {
    trig::sin_cos(x).0
}

/// The `cos` the compiled code calls: the runtime's, as [`jit_sin`].
extern "C" fn jit_cos(x: f64) -> f64 {
    trig::sin_cos(x).1
}

/// `sin x` and `cos x` at once, written to `out[0]`, `out[1]`: the runtime's `trig::sin_cos`,
/// which returns what [`jit_sin`] and [`jit_cos`] return (the tests check the compiled code
/// against the interpreter bit for bit).
///
/// # Safety
/// `out` points to two writable `f64`s (the compiled code's own stack slot).
unsafe extern "C" fn jit_sin_cos(x: f64, out: *mut f64) {
    let (s, c) = trig::sin_cos(x);
    // SAFETY: the caller's guarantee.
    unsafe {
        out.write(s);
        out.add(1).write(c);
    }
}

/// The sines and cosines of `n` values at once (`trig::sin_cos_array`, four at a time, the
/// bits of [`jit_sin_cos`] for each): reads `x[0..n]`, writes their sines to `x[0..n]` and
/// their cosines to `x[n..2n]`. A compiled function calls it once for all its angles (with
/// [`Lanes::Two`], `n` counts both lanes of each).
///
/// # Safety
/// `x` points to `2n` writable `f64`s, the first `n` readable (the compiled code's own stack
/// slot).
unsafe extern "C" fn jit_sin_cos_all(x: *mut f64, n: usize) {
    // SAFETY: the caller's guarantee.
    let x = unsafe { std::slice::from_raw_parts_mut(x, 2 * n) };
    for start in (0..n).step_by(4) {
        let m = (n - start).min(4);
        let mut lanes = [0.0; 4];
        lanes[..m].copy_from_slice(&x[start..start + m]);
        let (s, c) = trig::sin_cos_array(lanes);
        x[start..start + m].copy_from_slice(&s[..m]);
        x[n + start..n + start + m].copy_from_slice(&c[..m]);
    }
}

/// `sin` of two lanes in place: `x[i] = sin x[i]` for `i` in 0, 1.
///
/// # Safety
/// `x` points to two readable and writable `f64`s (the compiled code's own stack slot).
unsafe extern "C" fn jit_sin2(x: *mut f64) {
    // SAFETY: the caller's guarantee.
    unsafe {
        let ([s0, s1], _) = trig::sin_cos_array([x.read(), x.add(1).read()]);
        x.write(s0);
        x.add(1).write(s1);
    }
}

/// `cos` of two lanes in place, as [`jit_sin2`].
///
/// # Safety
/// As [`jit_sin2`].
unsafe extern "C" fn jit_cos2(x: *mut f64) {
    // SAFETY: the caller's guarantee.
    unsafe {
        let (_, [c0, c1]) = trig::sin_cos_array([x.read(), x.add(1).read()]);
        x.write(c0);
        x.add(1).write(c1);
    }
}

/// `sin` and `cos` of two lanes: reads `x[0]`, `x[1]`, writes their sines to `x[0]`, `x[1]`
/// and their cosines to `x[2]`, `x[3]` (`trig::sin_cos_array`, the bits of [`jit_sin_cos`]).
///
/// # Safety
/// `x` points to four writable `f64`s, the first two readable (the compiled code's own stack
/// slot).
unsafe extern "C" fn jit_sin_cos2(x: *mut f64) {
    // SAFETY: the caller's guarantee.
    unsafe {
        let ([s0, s1], [c0, c1]) = trig::sin_cos_array([x.read(), x.add(1).read()]);
        x.write(s0);
        x.add(1).write(s1);
        x.add(2).write(c0);
        x.add(3).write(c1);
    }
}

/// The executable memory of a finished [`JITModule`], freed when dropped.
struct CodeMemory(Option<JITModule>);

impl Drop for CodeMemory {
    fn drop(&mut self) {
        if let Some(module) = self.0.take() {
            // SAFETY: the module's functions are only reachable through the `Program` that
            // owns this memory (as `RawFn` pointers that never leave it, see
            // `Program::call_unchecked`), and `Program` is being dropped: no call can be
            // running (calls borrow the program) and none can follow.
            unsafe { module.free_memory() };
        }
    }
}

// SAFETY: the module is never accessed through a shared reference: after `finalize_definitions`
// it is only kept to be freed by `Drop`, which has exclusive access. Its memory is executable
// and read-only from then on, so sharing the function pointers between threads is sharing
// immutable code.
unsafe impl Sync for CodeMemory {}
// SAFETY: as above; moving the owner to another thread moves only the right to free the
// memory (an `munmap`, valid on any thread).
unsafe impl Send for CodeMemory {}

/// One compiled function.
#[derive(Clone, Debug)]
struct Compiled {
    name: String,
    code: Entry,
    outputs: usize,
    nodes: usize,
    reads: [bool; MAX_INPUTS],
}

/// Native functions compiled from one graph, owning their code.
///
/// Calls never allocate: a compiled function reads its input slices, keeps its intermediates in
/// registers and on its own stack frame, and writes its output slice. The code is freed when
/// the program is dropped.
///
/// `Program` is `Send` and `Sync`: the compiled code is immutable after compilation and
/// reentrant (it has no state besides its arguments), so any number of threads may call it at
/// once, each with its own output slice.
pub struct Program {
    functions: Vec<Compiled>,
    inputs: Vec<usize>,
    compile_time: Duration,
    nodes: usize,
    // Declared last: dropped after everything that names its code.
    _memory: CodeMemory,
}

impl fmt::Debug for Program {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Program")
            .field(
                "functions",
                &self
                    .functions
                    .iter()
                    .map(|c| (&c.name, c.outputs, c.nodes))
                    .collect::<Vec<_>>(),
            )
            .field("inputs", &self.inputs)
            .field("compile_time", &self.compile_time)
            .finish()
    }
}

impl Program {
    /// Number of functions.
    pub fn len(&self) -> usize {
        self.functions.len()
    }

    /// Whether the program has no function.
    pub fn is_empty(&self) -> bool {
        self.functions.is_empty()
    }

    /// The name of function `k`.
    pub fn name(&self, k: usize) -> Option<&str> {
        self.functions.get(k).map(|c| c.name.as_str())
    }

    /// The number of outputs function `k` writes.
    pub fn outputs(&self, k: usize) -> Option<usize> {
        self.functions.get(k).map(|c| c.outputs)
    }

    /// Which input slices function `k` reads (a slice it does not read may be null in
    /// [`Program::call_unchecked`]).
    pub fn reads(&self, k: usize) -> Option<[bool; MAX_INPUTS]> {
        self.functions.get(k).map(|c| c.reads)
    }

    /// Program nodes of function `k`.
    pub fn function_nodes(&self, k: usize) -> Option<usize> {
        self.functions.get(k).map(|c| c.nodes)
    }

    /// The lengths of the input slices.
    pub fn input_lengths(&self) -> &[usize] {
        &self.inputs
    }

    /// The wall time compilation took (IR construction, code generation and linking).
    pub fn compile_time(&self) -> Duration {
        self.compile_time
    }

    /// Program nodes of all functions together (what [`CompileOptions::max_nodes`] bounds).
    pub fn nodes(&self) -> usize {
        self.nodes
    }

    /// Runs function `k` on `inputs` (one slice per input of the program, of its length),
    /// writing its outputs to `out`.
    ///
    /// # Errors
    /// A [`CallError`] naming the function, slice or length that does not fit; nothing is
    /// written then.
    pub fn call(&self, k: usize, inputs: &[&[f64]], out: &mut [f64]) -> Result<(), CallError> {
        let f = self.functions.get(k).ok_or(CallError::NoFunction {
            index: k,
            len: self.functions.len(),
        })?;
        if inputs.len() != self.inputs.len() {
            return Err(CallError::InputCount {
                expected: self.inputs.len(),
                got: inputs.len(),
            });
        }
        for (slice, (given, &expected)) in inputs.iter().zip(&self.inputs).enumerate() {
            if given.len() != expected {
                return Err(CallError::InputLength {
                    slice,
                    expected,
                    got: given.len(),
                });
            }
        }
        if out.len() != f.outputs {
            return Err(CallError::OutputLength {
                function: f.name.clone(),
                expected: f.outputs,
                got: out.len(),
            });
        }
        if matches!(f.code, Entry::Two(_)) {
            return Err(CallError::TwoLanes);
        }
        let mut ptrs = [std::ptr::null(); MAX_INPUTS];
        for (p, s) in ptrs.iter_mut().zip(inputs) {
            *p = s.as_ptr();
        }
        // SAFETY: every input slice and the output slice were checked to have the lengths
        // the function was compiled for.
        unsafe { self.call_unchecked(k, ptrs, out.as_mut_ptr()) };
        Ok(())
    }

    /// How many states each function evaluates per call.
    pub fn lanes(&self) -> Lanes {
        match self.functions.first().map(|f| f.code) {
            Some(Entry::Two(_)) => Lanes::Two,
            _ => Lanes::One,
        }
    }

    /// Runs function `k` on raw pointers, without checks.
    ///
    /// # Safety
    /// The program was compiled with [`Lanes::One`]; `k < self.len()`; `inputs[i]` points to
    /// [`Program::input_lengths`]`()[i]` readable `f64`s for every input slice that function
    /// `k` reads ([`Program::reads`]; the others may be anything, null included); `out` points
    /// to [`Program::outputs`]`(k)` writable `f64`s that no input overlaps.
    #[inline]
    pub unsafe fn call_unchecked(&self, k: usize, inputs: [*const f64; MAX_INPUTS], out: *mut f64) {
        // SAFETY: the caller guarantees `k` is in range.
        let f = unsafe { self.functions.get_unchecked(k) };
        match f.code {
            // SAFETY: the code is alive while `self` is (it is freed only when the program is
            // dropped), was compiled for this signature, reads `inputs[i][0..len_i]` for the
            // program's slices and writes `out[0..outputs]`, which the caller guarantees
            // valid.
            Entry::One(code) => unsafe { code(inputs[0], inputs[1], inputs[2], inputs[3], out) },
            // A one-lane call of a two-lane program: the caller's guarantee excludes it; both
            // lanes on the same state keep it memory-safe anyway.
            // SAFETY: as above, the second state being the first.
            Entry::Two(code) => unsafe {
                code(
                    inputs[0], inputs[1], inputs[2], inputs[3], out, inputs[0], inputs[1],
                    inputs[2], inputs[3], out,
                )
            },
        }
    }

    /// Runs function `k` of a [`Lanes::Two`] program on two states at once, without checks:
    /// `a` and `b` are each state's input pointers and output pointer, as
    /// [`Program::call_unchecked`] takes them. A one-lane program runs the two states one
    /// after the other.
    ///
    /// # Safety
    /// `k < self.len()`; for each of `a` and `b`, the guarantees of
    /// [`Program::call_unchecked`] (without the one-lane condition); the two outputs do not
    /// overlap each other or any input.
    #[inline]
    pub unsafe fn call_pair_unchecked(
        &self,
        k: usize,
        a: ([*const f64; MAX_INPUTS], *mut f64),
        b: ([*const f64; MAX_INPUTS], *mut f64),
    ) {
        // SAFETY: the caller guarantees `k` is in range.
        let f = unsafe { self.functions.get_unchecked(k) };
        let ((ia, oa), (ib, ob)) = (a, b);
        match f.code {
            // SAFETY: as in `call_unchecked`, for each state.
            Entry::Two(code) => unsafe {
                code(
                    ia[0], ia[1], ia[2], ia[3], oa, ib[0], ib[1], ib[2], ib[3], ob,
                )
            },
            // SAFETY: as above.
            Entry::One(code) => unsafe {
                code(ia[0], ia[1], ia[2], ia[3], oa);
                code(ib[0], ib[1], ib[2], ib[3], ob);
            },
        }
    }
}

/// Where each symbol of the graph is read from: `(slice, offset)`.
fn symbol_slots(
    graph: &Graph,
    inputs: &[Range<usize>],
) -> Result<Vec<(usize, usize)>, CompileError> {
    if inputs.len() > MAX_INPUTS {
        return Err(CompileError::Inputs(format!(
            "at most {MAX_INPUTS} input slices, got {}",
            inputs.len()
        )));
    }
    let n = graph.symbol_count();
    let mut slots: Vec<Option<(usize, usize)>> = vec![None; n];
    for (s, r) in inputs.iter().enumerate() {
        if r.end > n || r.start > r.end {
            return Err(CompileError::Inputs(format!(
                "slice {s} takes symbols {}..{}, but the graph has {n} symbols",
                r.start, r.end
            )));
        }
        for (offset, k) in r.clone().enumerate() {
            if let Some((other, _)) = slots[k] {
                return Err(CompileError::Inputs(format!(
                    "symbol {k} (`{}`) is in slices {other} and {s}",
                    graph.symbol_name(k)
                )));
            }
            slots[k] = Some((s, offset));
        }
    }
    slots
        .into_iter()
        .enumerate()
        .map(|(k, slot)| {
            slot.ok_or_else(|| {
                CompileError::Inputs(format!(
                    "symbol {k} (`{}`) is in no input slice",
                    graph.symbol_name(k)
                ))
            })
        })
        .collect()
}

/// The total program nodes of `functions` (each function's program counted on its own), with
/// the outputs checked to be nodes of `graph`.
pub fn program_nodes(graph: &Graph, functions: &[FunctionSpec]) -> Result<usize, CompileError> {
    let mut total = 0;
    for f in functions {
        if let Some((output, node)) = f
            .outputs
            .iter()
            .enumerate()
            .find(|(_, id)| id.index() >= graph.len())
        {
            return Err(CompileError::UnknownNode {
                function: f.name.clone(),
                output,
                node: node.index(),
                len: graph.len(),
            });
        }
        total += graph.needed(&f.outputs).iter().filter(|n| **n).count();
    }
    Ok(total)
}

/// The estimated compile time of `nodes` program nodes.
pub fn estimate(nodes: usize) -> Duration {
    Duration::from_nanos(nodes as u64 * NANOS_PER_NODE)
}

/// Compiles `functions` of `graph` to native code for this machine.
///
/// Input slice `i` holds the values of the symbols `inputs[i]` (a range of symbol indices), so
/// the ranges must cover every symbol of the graph once. The size is checked first: more than
/// [`CompileOptions::max_nodes`] program nodes are refused with [`CompileError::TooLarge`]
/// before anything is compiled.
///
/// # Errors
/// [`CompileError`]: too large, an output that is not a node of the graph, input ranges that
/// do not cover the symbols, or a failure of the code generator.
pub fn compile(
    graph: &Graph,
    inputs: &[Range<usize>],
    functions: &[FunctionSpec],
    options: &CompileOptions,
) -> Result<Program, CompileError> {
    let slots = symbol_slots(graph, inputs)?;
    let nodes = program_nodes(graph, functions)?;
    if nodes > options.max_nodes {
        return Err(CompileError::TooLarge {
            nodes,
            limit: options.max_nodes,
            estimated: estimate(nodes),
        });
    }
    let start = Instant::now();
    let mut flags = settings::builder();
    let opt = match options.opt_level {
        OptLevel::None => "none",
        OptLevel::Speed => "speed",
    };
    for (name, value) in [
        ("opt_level", opt),
        ("use_colocated_libcalls", "false"),
        ("is_pic", "false"),
        (
            "enable_verifier",
            if cfg!(debug_assertions) {
                "true"
            } else {
                "false"
            },
        ),
    ] {
        flags
            .set(name, value)
            .map_err(|e| backend(format!("setting {name}"), e))?;
    }
    let isa = cranelift_native::builder()
        .map_err(|e| CompileError::UnsupportedHost(e.to_string()))?
        .finish(settings::Flags::new(flags))
        .map_err(|e| backend("the target", e))?;
    let mut builder = JITBuilder::with_isa(isa, default_libcall_names());
    builder.symbol("armdyn_jit_sin", jit_sin as *const u8);
    builder.symbol("armdyn_jit_cos", jit_cos as *const u8);
    builder.symbol("armdyn_jit_sin_cos", jit_sin_cos as *const u8);
    builder.symbol("armdyn_jit_sin2", jit_sin2 as *const u8);
    builder.symbol("armdyn_jit_cos2", jit_cos2 as *const u8);
    builder.symbol("armdyn_jit_sin_cos2", jit_sin_cos2 as *const u8);
    builder.symbol("armdyn_jit_sin_cos_all", jit_sin_cos_all as *const u8);
    let mut module = JITModule::new(builder);
    let two = options.lanes == Lanes::Two;

    let ptr = module.target_config().pointer_type();
    let call_conv = module.isa().default_call_conv();
    let mut unary = Signature::new(call_conv);
    unary.params.push(AbiParam::new(types::F64));
    unary.returns.push(AbiParam::new(types::F64));
    let sin_id = module
        .declare_function("armdyn_jit_sin", Linkage::Import, &unary)
        .map_err(|e| backend("declaring sin", e))?;
    let cos_id = module
        .declare_function("armdyn_jit_cos", Linkage::Import, &unary)
        .map_err(|e| backend("declaring cos", e))?;
    let mut pair = Signature::new(call_conv);
    pair.params.push(AbiParam::new(types::F64));
    pair.params.push(AbiParam::new(ptr));
    let sin_cos_id = module
        .declare_function("armdyn_jit_sin_cos", Linkage::Import, &pair)
        .map_err(|e| backend("declaring sin_cos", e))?;
    // The two-lane helpers take one pointer to their stack slot.
    let mut in_place = Signature::new(call_conv);
    in_place.params.push(AbiParam::new(ptr));
    let mut lane_id = |name: &str| {
        module
            .declare_function(name, Linkage::Import, &in_place)
            .map_err(|e| backend(format!("declaring {name}"), e))
    };
    let (sin2_id, cos2_id, sin_cos2_id) = (
        lane_id("armdyn_jit_sin2")?,
        lane_id("armdyn_jit_cos2")?,
        lane_id("armdyn_jit_sin_cos2")?,
    );
    let mut all = Signature::new(call_conv);
    all.params.push(AbiParam::new(ptr));
    all.params.push(AbiParam::new(ptr));
    let sin_cos_all_id = module
        .declare_function("armdyn_jit_sin_cos_all", Linkage::Import, &all)
        .map_err(|e| backend("declaring sin_cos_all", e))?;
    let mut sig = Signature::new(call_conv);
    for _ in 0..(MAX_INPUTS + 1) * if two { 2 } else { 1 } {
        sig.params.push(AbiParam::new(ptr));
    }

    // The IR of every function, built here (it needs the module's declarations) …
    let mut fctx = FunctionBuilderContext::new();
    let mut ids = Vec::with_capacity(functions.len());
    let mut irs = Vec::with_capacity(functions.len());
    for (k, f) in functions.iter().enumerate() {
        let id = module
            .declare_function(&format!("f{k}"), Linkage::Local, &sig)
            .map_err(|e| backend(format!("declaring `{}`", f.name), e))?;
        let mut func =
            Function::with_name_signature(UserFuncName::user(0, id.as_u32()), sig.clone());
        {
            let mut b = FunctionBuilder::new(&mut func, &mut fctx);
            let sin = module.declare_func_in_func(sin_id, b.func);
            let cos = module.declare_func_in_func(cos_id, b.func);
            let sin_cos = module.declare_func_in_func(sin_cos_id, b.func);
            let sin_cos_all = module.declare_func_in_func(sin_cos_all_id, b.func);
            let lanes = two.then(|| LaneCalls {
                sin: module.declare_func_in_func(sin2_id, b.func),
                cos: module.declare_func_in_func(cos2_id, b.func),
                sin_cos: module.declare_func_in_func(sin_cos2_id, b.func),
            });
            // Two f64 for `sin_cos`, four (two vectors) for the two-lane helpers.
            let pair = b.create_sized_stack_slot(StackSlotData::new(
                StackSlotKind::ExplicitSlot,
                if two { 32 } else { 16 },
                4,
            ));
            let block = b.create_block();
            b.append_block_params_for_function_params(block);
            b.switch_to_block(block);
            b.seal_block(block);
            let params = b.block_params(block).to_vec();
            let mut e = Emitter {
                graph,
                slots: &slots,
                params: &params,
                values: vec![None; graph.len()],
                sin,
                cos,
                sin_cos,
                sin_cos_all,
                lanes,
                pair,
                ptr,
                partner: HashMap::new(),
            };
            e.function(&mut b, &f.outputs);
            b.ins().return_(&[]);
            b.finalize(module.target_config());
        }
        ids.push(id);
        irs.push(func);
    }
    // … then machine code on several threads (code generation is most of the time and each
    // function is independent), largest functions first to the least loaded thread …
    let sizes: Vec<usize> = functions
        .iter()
        .map(|f| graph.needed(&f.outputs).iter().filter(|n| **n).count())
        .collect();
    let threads = match options.threads {
        0 => std::thread::available_parallelism().map_or(1, |n| n.get()),
        t => t,
    }
    .clamp(1, functions.len().max(1));
    let mut by_size: Vec<usize> = (0..functions.len()).collect();
    by_size.sort_by_key(|k| std::cmp::Reverse(sizes[*k]));
    let mut work: Vec<(usize, Vec<(usize, Function)>)> =
        (0..threads).map(|_| (0, Vec::new())).collect();
    let mut slots_ir: Vec<Option<Function>> = irs.into_iter().map(Some).collect();
    for k in by_size {
        let w = work
            .iter_mut()
            .min_by_key(|(load, _)| *load)
            .expect("at least one thread");
        w.0 += sizes[k];
        w.1.push((k, slots_ir[k].take().expect("each function once")));
    }
    let isa = module.isa();
    let generate = |batch: Vec<(usize, Function)>| -> Result<Vec<(usize, Machine)>, CompileError> {
        let mut out = Vec::with_capacity(batch.len());
        for (k, func) in batch {
            let mut ctx = Context::for_function(func);
            ctx.compile(isa, &mut ControlPlane::default())
                .map_err(|e| {
                    backend(
                        format!("compiling `{}`", functions[k].name),
                        format!("{:?}", e.inner),
                    )
                })?;
            let Some(code) = ctx.compiled_code() else {
                return Err(backend(
                    format!("compiling `{}`", functions[k].name),
                    "no code",
                ));
            };
            let bytes = code.code_buffer().to_vec();
            let alignment = u64::from(code.buffer.alignment);
            let relocs = code
                .buffer
                .relocs()
                .iter()
                .map(|r| ModuleReloc::from_mach_reloc(r, &ctx.func, ids[k]))
                .collect();
            out.push((
                k,
                Machine {
                    bytes,
                    alignment,
                    relocs,
                },
            ));
        }
        Ok(out)
    };
    let mut batches: Vec<Vec<(usize, Function)>> = work.into_iter().map(|(_, b)| b).collect();
    let first = batches.pop().unwrap_or_default();
    let results: Vec<Result<Vec<(usize, Machine)>, CompileError>> = std::thread::scope(|scope| {
        let handles: Vec<_> = batches
            .into_iter()
            .map(|b| scope.spawn(|| generate(b)))
            .collect();
        let mut results = vec![generate(first)];
        for h in handles {
            results.push(h.join().unwrap_or_else(|_| {
                Err(backend(
                    "code generation",
                    "a code generation thread panicked",
                ))
            }));
        }
        results
    });
    // … and linked here.
    for result in results {
        for (k, m) in result? {
            module
                .define_function_bytes(ids[k], m.alignment, &m.bytes, &m.relocs)
                .map_err(|e| backend(format!("defining `{}`", functions[k].name), e))?;
        }
    }
    module
        .finalize_definitions()
        .map_err(|e| backend("linking", e))?;
    let compiled = functions
        .iter()
        .zip(&ids)
        .map(|(f, id)| {
            let raw = module.get_finalized_function(*id);
            let code = if two {
                // SAFETY: `raw` is the entry of a function just compiled with the signature
                // `sig`, which is `RawFn2`'s under the platform's C calling convention (ten
                // pointers in, nothing out).
                Entry::Two(unsafe { std::mem::transmute::<*const u8, RawFn2>(raw) })
            } else {
                // SAFETY: as above, `RawFn`'s signature (five pointers in, nothing out).
                Entry::One(unsafe { std::mem::transmute::<*const u8, RawFn>(raw) })
            };
            let program = graph.program(&f.outputs);
            let mut reads = [false; MAX_INPUTS];
            for id in &program {
                if let Some(k) = graph.as_symbol(*id) {
                    reads[slots[k].0] = true;
                }
            }
            Compiled {
                name: f.name.clone(),
                code,
                outputs: f.outputs.len(),
                nodes: program.len(),
                reads,
            }
        })
        .collect();
    Ok(Program {
        functions: compiled,
        inputs: inputs.iter().map(|r| r.len()).collect(),
        compile_time: start.elapsed(),
        nodes,
        _memory: CodeMemory(Some(module)),
    })
}

/// The machine code of one function, before linking.
struct Machine {
    bytes: Vec<u8>,
    alignment: u64,
    relocs: Vec<ModuleReloc>,
}

/// The translation of one function's program.
struct Emitter<'a> {
    graph: &'a Graph,
    slots: &'a [(usize, usize)],
    params: &'a [Value],
    /// The values of the nodes emitted so far (symbols once loaded, negations once needed).
    values: Vec<Option<Value>>,
    sin: FuncRef,
    cos: FuncRef,
    /// `sin_cos(x, &mut [f64; 2])`, for an argument whose sine and cosine are both needed.
    sin_cos: FuncRef,
    /// `sin_cos_all(x, n)`: every angle of the function at once.
    sin_cos_all: FuncRef,
    /// With [`Lanes::Two`]: the two-lane helpers (every value is then an `F64X2`, lane 0 the
    /// first state, lane 1 the second; the parameters after `MAX_INPUTS + 1` are the second
    /// state's pointers).
    lanes: Option<LaneCalls>,
    /// The stack slot `sin_cos` writes to.
    pair: StackSlot,
    /// The pointer type.
    ptr: types::Type,
    /// `sin a ↔ cos a` for the arguments of which the function needs both.
    partner: HashMap<Id, Id>,
}

/// The two-lane `sin`, `cos` and `sin_cos`, each on the emitter's stack slot.
struct LaneCalls {
    sin: FuncRef,
    cos: FuncRef,
    sin_cos: FuncRef,
}

impl Emitter<'_> {
    /// The constant `x` (in both lanes with [`Lanes::Two`]).
    fn constant(&self, b: &mut FunctionBuilder, x: f64) -> Value {
        if self.lanes.is_some() {
            let bytes: Vec<u8> = [x.to_le_bytes(), x.to_le_bytes()].concat();
            let c = b.func.dfg.constants.insert(ConstantData::from(bytes));
            b.ins().vconst(types::F64X2, c)
        } else {
            b.ins().f64const(x)
        }
    }

    /// Stores `v` to output `k` (each lane to its state's output).
    fn store(&self, b: &mut FunctionBuilder, v: Value, k: usize) {
        let offset = (8 * k) as i32;
        if self.lanes.is_some() {
            for lane in 0..2u8 {
                let x = b.ins().extractlane(v, lane);
                let out = self.params[MAX_INPUTS + usize::from(lane) * (MAX_INPUTS + 1)];
                b.ins().store(MemFlagsData::trusted(), x, out, offset);
            }
        } else {
            b.ins()
                .store(MemFlagsData::trusted(), v, self.params[MAX_INPUTS], offset);
        }
    }

    /// The value of an operand: constants fresh at each use, symbols loaded at the first use,
    /// negations computed at the first use that is not a subtraction.
    fn value(&mut self, b: &mut FunctionBuilder, id: Id) -> Value {
        if let Some(v) = self.values[id.index()] {
            return v;
        }
        match self.graph.node(id) {
            Node::Num(bits) => self.constant(b, f64::from_bits(bits)),
            Node::Sym(k) => {
                let (slice, offset) = self.slots[k as usize];
                let flags = MemFlagsData::trusted().with_readonly();
                let offset = (8 * offset) as i32;
                let first = b.ins().load(types::F64, flags, self.params[slice], offset);
                let v = if self.lanes.is_some() {
                    let second = self.params[MAX_INPUTS + 1 + slice];
                    let second = b.ins().load(types::F64, flags, second, offset);
                    let v = b.ins().scalar_to_vector(types::F64X2, first);
                    b.ins().insertlane(v, second, 1)
                } else {
                    first
                };
                self.values[id.index()] = Some(v);
                v
            }
            Node::Neg(a) => {
                let a = self.value(b, a);
                let v = b.ins().fneg(a);
                self.values[id.index()] = Some(v);
                v
            }
            // Computed nodes are emitted in order before their first use.
            _ => unreachable!("node {} used before it was emitted", id.index()),
        }
    }

    /// Emits the computed node `id`.
    fn node(&mut self, b: &mut FunctionBuilder, id: Id) {
        if self.values[id.index()].is_some() {
            // The partner of a `sin_cos` pair, computed with it.
            return;
        }
        let v = match self.graph.node(id) {
            Node::Num(_) | Node::Sym(_) | Node::Neg(_) => return,
            Node::Cos(a) | Node::Sin(a) if self.partner.contains_key(&id) => {
                // Both at once; the partner is set here and skipped when its turn comes.
                let x = self.value(b, a);
                let addr = b.ins().stack_addr(self.ptr, self.pair, 0);
                let (s, c) = if let Some(lanes) = &self.lanes {
                    b.ins().stack_store(self.ptr, x, self.pair, 0);
                    b.ins().call(lanes.sin_cos, &[addr]);
                    (
                        b.ins().stack_load(self.ptr, types::F64X2, self.pair, 0),
                        b.ins().stack_load(self.ptr, types::F64X2, self.pair, 16),
                    )
                } else {
                    b.ins().call(self.sin_cos, &[x, addr]);
                    (
                        b.ins().stack_load(self.ptr, types::F64, self.pair, 0),
                        b.ins().stack_load(self.ptr, types::F64, self.pair, 8),
                    )
                };
                let other = self.partner[&id];
                let (v, w) = if matches!(self.graph.node(id), Node::Sin(_)) {
                    (s, c)
                } else {
                    (c, s)
                };
                self.values[other.index()] = Some(w);
                v
            }
            Node::Cos(a) | Node::Sin(a) => {
                let sine = matches!(self.graph.node(id), Node::Sin(_));
                let a = self.value(b, a);
                if let Some(lanes) = &self.lanes {
                    let f = if sine { lanes.sin } else { lanes.cos };
                    b.ins().stack_store(self.ptr, a, self.pair, 0);
                    let addr = b.ins().stack_addr(self.ptr, self.pair, 0);
                    b.ins().call(f, &[addr]);
                    b.ins().stack_load(self.ptr, types::F64X2, self.pair, 0)
                } else {
                    let f = if sine { self.sin } else { self.cos };
                    let call = b.ins().call(f, &[a]);
                    b.inst_results(call)[0]
                }
            }
            Node::Add(x, y) => match (self.graph.node(x), self.graph.node(y)) {
                (_, Node::Neg(ny)) => {
                    let (x, ny) = (self.value(b, x), self.value(b, ny));
                    b.ins().fsub(x, ny)
                }
                (Node::Neg(nx), _) => {
                    let (y, nx) = (self.value(b, y), self.value(b, nx));
                    b.ins().fsub(y, nx)
                }
                _ => {
                    let (x, y) = (self.value(b, x), self.value(b, y));
                    b.ins().fadd(x, y)
                }
            },
            Node::Mul(x, y) => {
                let (x, y) = (self.value(b, x), self.value(b, y));
                b.ins().fmul(x, y)
            }
            Node::Recip(x) => {
                let x = self.value(b, x);
                let one = self.constant(b, 1.0);
                b.ins().fdiv(one, x)
            }
            Node::Sqrt(x) => {
                let x = self.value(b, x);
                b.ins().sqrt(x)
            }
        };
        self.values[id.index()] = Some(v);
    }

    /// The whole function: trig first, then the rest, each output stored once its node is.
    fn function(&mut self, b: &mut FunctionBuilder, outputs: &[Id]) {
        let g = self.graph;
        let program = g.program(outputs);
        // Output slots of each node.
        let mut slots_of: Vec<Vec<usize>> = vec![Vec::new(); g.len()];
        for (k, o) in outputs.iter().enumerate() {
            slots_of[o.index()].push(k);
        }
        let trig: Vec<Id> = program
            .iter()
            .copied()
            .filter(|id| matches!(g.node(*id), Node::Sin(_) | Node::Cos(_)))
            .collect();
        if !self.all_angles_at_once(b, &trig) {
            self.pairs(&trig);
        }
        let mut order = g.program(&trig);
        let early = g.needed(&trig);
        order.extend(
            program
                .iter()
                .filter(|id| !early.get(id.index()).copied().unwrap_or(false)),
        );
        for id in order {
            self.node(b, id);
            if !slots_of[id.index()].is_empty() {
                let v = self.value(b, id);
                for &k in &slots_of[id.index()] {
                    self.store(b, v, k);
                }
            }
        }
    }

    /// The sines and cosines of every argument in `trig` by one `sin_cos_all` call (their
    /// arguments' programs first), if no argument needs a sine or cosine itself; false (and
    /// nothing emitted) otherwise.
    fn all_angles_at_once(&mut self, b: &mut FunctionBuilder, trig: &[Id]) -> bool {
        let g = self.graph;
        let (args, of_arg) = by_argument(g, trig);
        if args.is_empty() {
            return true;
        }
        let needed = g.needed(&args);
        if trig
            .iter()
            .any(|id| needed.get(id.index()).copied().unwrap_or(false))
        {
            return false;
        }
        for id in g.program(&args) {
            self.node(b, id);
        }
        let (ty, width) = if self.lanes.is_some() {
            (types::F64X2, 2)
        } else {
            (types::F64, 1)
        };
        let n = args.len() * width;
        let slot = b.create_sized_stack_slot(StackSlotData::new(
            StackSlotKind::ExplicitSlot,
            u32::try_from(16 * n).expect("a function's angles fit a stack slot"),
            4,
        ));
        for (i, &a) in args.iter().enumerate() {
            let v = self.value(b, a);
            b.ins()
                .stack_store(self.ptr, v, slot, (8 * width * i) as i32);
        }
        let addr = b.ins().stack_addr(self.ptr, slot, 0);
        let count = b.ins().iconst(self.ptr, n as i64);
        b.ins().call(self.sin_cos_all, &[addr, count]);
        for (i, a) in args.iter().enumerate() {
            let (sin, cos) = of_arg[a];
            if let Some(sin) = sin {
                let v = b
                    .ins()
                    .stack_load(self.ptr, ty, slot, (8 * width * i) as i32);
                self.values[sin.index()] = Some(v);
            }
            if let Some(cos) = cos {
                let v = b
                    .ins()
                    .stack_load(self.ptr, ty, slot, (8 * (n + width * i)) as i32);
                self.values[cos.index()] = Some(v);
            }
        }
        true
    }

    /// `sin a ↔ cos a` partners for the per-node calls: one `sin_cos` call for an argument
    /// whose sine and cosine are both needed.
    fn pairs(&mut self, trig: &[Id]) {
        // Arguments with both a sine and a cosine: one `sin_cos` call each.
        for (s, c) in by_argument(self.graph, trig).1.into_values() {
            if let (Some(s), Some(c)) = (s, c) {
                self.partner.insert(s, c);
                self.partner.insert(c, s);
            }
        }
    }
}

/// An argument's `sin a` and `cos a` nodes (either may be absent).
type SinCos = (Option<Id>, Option<Id>);

/// The arguments of the sines and cosines in `trig`, in order of first use, and each
/// argument's [`SinCos`].
fn by_argument(g: &Graph, trig: &[Id]) -> (Vec<Id>, HashMap<Id, SinCos>) {
    let mut args: Vec<Id> = Vec::new();
    let mut of_arg: HashMap<Id, SinCos> = HashMap::new();
    for &id in trig {
        let (a, sine) = match g.node(id) {
            Node::Sin(a) => (a, true),
            Node::Cos(a) => (a, false),
            _ => continue,
        };
        let e = of_arg.entry(a).or_insert_with(|| {
            args.push(a);
            (None, None)
        });
        if sine {
            e.0 = Some(id);
        } else {
            e.1 = Some(id);
        }
    }
    (args, of_arg)
}
