//! Run-time compilation of armdyn's expression graphs to native code: a model loaded at run
//! time (a URDF, a model file edited a minute ago) runs at the speed of the code generated for
//! it at build time, without a C compiler, rustc or files.
//!
//! * [`compile`] turns the outputs of an [`armdyn_expr::Graph`] into native functions
//!   ([`Program`]): inputs and outputs are flat `f64` slices, every sine and cosine of a
//!   function comes from one call of the runtime's vector routine
//!   ([`armdyn_runtime::trig`], within 1 ulp of the platform's `sin`/`cos`; registered on the
//!   JIT, not looked up), and the operations are the graph's own in its order, so a compiled function returns what
//!   [`Graph::eval`](armdyn_expr::Graph::eval) returns. A program larger than
//!   [`CompileOptions::max_nodes`] is refused before any work, with an estimate of its compile
//!   time ([`CompileError::TooLarge`]).
//! * [`CompiledSpatial`] compiles the structured equations of a spatial chain
//!   ([`armdyn_spatial::derive`]) and [`CompiledArm`] is its `N`-joint view, which implements
//!   the runtime's `ArmDynamics`, `HandKinematics<f64, N, 3>`, `TipPose` and `ArmDerivatives`,
//!   so every simulator, planner and controller runs on it unchanged.
//!
//! # Compilation on first use
//!
//! A [`CompiledSpatial`] compiles each [`Function`] (one per trait method) when it is first
//! called, unless [`ArmOptions::eager`] named it or [`CompiledSpatial::compile`] compiled it
//! before: a run pays only for what it calls (a simulation: forward dynamics and the energies,
//! 3 of 17 functions). The size of every function is checked at construction, so the node
//! limit refuses a model before any work as before. A first call waits for its function's
//! compilation (milliseconds; other threads calling it meanwhile wait too); every later call
//! is one atomic load more than a plain native call and allocates nothing. A program that
//! cannot afford the first call's wait (a real-time loop) compiles what it needs up front.
//!
//! # Memory and threads
//!
//! A [`Program`] owns the executable memory of its functions and frees it when dropped; its
//! function pointers never leave it, and a call borrows the program, so no call can outlive
//! the code. Calls allocate nothing (intermediates live in registers and the function's own
//! stack frame). `Program` is `Send` and `Sync`: after compilation the code is immutable and
//! has no state but its arguments, so threads may call it at once, each with its own outputs.
//!
//! # Why Cranelift
//!
//! The back end had to compile in-process, from Rust, on every machine that builds armdyn with
//! cargo alone, in milliseconds. Cranelift (the code generator of Wasmtime, maintained by the
//! Bytecode Alliance with monthly releases) is pure Rust, needs no system library, targets
//! x86-64, AArch64, RISC-V and s390x, and is built to compile quickly. The alternatives looked
//! at: LLVM through `inkwell`/`llvm-sys` (better optimization, but a matching LLVM installation
//! at build time and compile times an order of magnitude longer — and the graph is already free
//! of common subexpressions and known zeros, which is most of what an optimizer would find),
//! `gccjit` (needs libgccjit installed), `dynasm-rs` (an assembler: instruction selection and
//! register allocation by hand for each architecture), and WebAssembly through Wasmtime (the
//! same Cranelift behind a sandbox and a second translation). The interpreter
//! ([`Graph::eval`](armdyn_expr::Graph::eval)) stays as the oracle.
//!
//! # Example
//!
//! ```
//! use armdyn_expr::Graph;
//! use armdyn_jit::{CompileOptions, FunctionSpec, compile};
//!
//! // f(x, y) = (x·y + cos x, sin y), x and y in two input slices.
//! let mut g = Graph::new();
//! let (x, y) = (g.symbol("x"), g.symbol("y"));
//! let xy = g.mul(x, y);
//! let cx = g.cos(x);
//! let f0 = g.add(xy, cx);
//! let f1 = g.sin(y);
//! let spec = FunctionSpec { name: "f".into(), outputs: vec![f0, f1] };
//! let program = compile(&g, &[0..1, 1..2], &[spec], &CompileOptions::default())?;
//! let mut out = [0.0; 2];
//! program.call(0, &[&[0.5], &[2.0]], &mut out)?;
//! // The runtime's sine and cosine, within 1 ulp of the system library's.
//! let (s, c) = (armdyn_runtime::trig::sin_cos(2.0).0, armdyn_runtime::trig::sin_cos(0.5).1);
//! assert_eq!(out, [0.5 * 2.0 + c, s]);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

pub mod arm;
pub mod program;
pub mod select;

pub use arm::{
    ArmError, ArmOptions, CompiledArm, CompiledSpatial, Function, Functions, MAX_JOINTS,
};
pub use program::{
    CallError, CompileError, CompileOptions, FunctionSpec, Lanes, MAX_INPUTS, OptLevel, Program,
    compile, estimate, program_nodes,
};
