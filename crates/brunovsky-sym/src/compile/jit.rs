//! The native backend: a [`Compiled`] program translated to machine code with Cranelift.
//!
//! Each instruction becomes the same IEEE operation (`fadd`, `fsub`, `fmul`, `fdiv`, `fneg`,
//! `fabs`, `sqrt`, constants) in the same order with the same operands, so no rounding differs
//! from the interpreter: Cranelift neither reassociates floating-point arithmetic nor contracts
//! `a + c*b` into a fused multiply-add. `sin`, `cos`, `tan`, `exp`, `ln`, `powf` and `sin_cos`
//! are calls to `extern "C"` shims around the very functions the interpreter calls
//! ([`crate::math`] for `sin`, `cos` and `sin_cos`, the standard library's `f64` methods for the
//! others; registered with [`JITBuilder::symbol`]), so they return the same bits. The result
//! equals the interpreter's bit for bit (tested in `tests/native.rs`).
//!
//! Registers become SSA values; Cranelift's register allocator keeps them in machine registers
//! or spills them to its own stack frame. A large program is split into functions ("chunks") of at
//! most [`CHUNK_OPS`] instructions, because register allocation is superlinear in the size of one
//! function: a register read by a later chunk (or an output) is stored to the scratch slice at its
//! own index, and a later chunk loads it from there. Inputs are read from the input slice
//! directly. Compile time thus grows linearly with the program.
//!
//! # Safety argument (all `unsafe` of the crate is in this module)
//! 1. *Calling generated code.* Each chunk has the signature
//!    `extern "C" fn(inputs: *const f64, scratch: *mut f64, out: *mut f64)` that
//!    [`NativeProgram::new`] declared, and reads `inputs[r]` only for `r < n_inputs`, reads and
//!    writes `scratch[r]` only for registers `r < n_regs` and writes `out[i]` only for
//!    `i < n_outputs` (those are the only loads and stores emitted, at byte offsets `8 r` /
//!    `8 i`; outputs `i`, `i + 1` are written by one unaligned 16-byte store at `8 i` only when
//!    `i + 1 < n_outputs`, so it covers exactly those two). [`NativeProgram::eval`] asserts `inputs.len() == n_inputs`,
//!    `scratch.len() == n_regs`, `out.len() == n_outputs` before the calls, and the three slices
//!    are distinct borrows (one shared, two exclusive), so every access is in bounds, aligned
//!    (`f64` slices) and unaliased.
//! 2. *The code stays alive.* The function pointers are only reachable through a
//!    [`NativeProgram`], which holds an `Arc` of the module that owns the code memory; the memory
//!    is freed (`JITModule::free_memory`) in the `Drop` of the last `Arc`, when no pointer can be
//!    called any more. After `finalize_definitions` the module is never touched again (the
//!    `Mutex` around it is only locked in `Drop`), so sharing the pointers across threads is
//!    sharing immutable machine code.
//! 3. *The `sin_cos` shim* writes two `f64`s through a pointer to a 16-byte, 8-aligned stack slot
//!    of the calling chunk's frame, which is live for the duration of the call.
//! 4. *The `transmute`* turns the finalized code address of a function declared with the signature
//!    above into a function pointer of that signature (`extern "C"` = the module's default
//!    calling convention on the host, which is what `make_signature` uses).
//! 5. *No scratch for one chunk.* A program of one chunk stores no register to the scratch (no
//!    later chunk reads one) and loads none from it (every register it reads is an input or
//!    defined earlier in the same function), so [`NativeProgram::eval_without_scratch`] passes a
//!    dangling, never dereferenced scratch pointer; it refuses (panics on) programs of several
//!    chunks.
//! 6. *[`Direct`]* is a copy of the function pointer of a one-chunk program with its input and
//!    output counts; it is created only by [`NativeProgram::direct`] and kept only inside the
//!    [`super::FastProgram`] that also holds that `NativeProgram` (so the code stays alive,
//!    argument 2), and its `call` checks the two lengths before the call (argument 1, with the
//!    dangling scratch of argument 5).
#![allow(unsafe_code)]

use std::collections::HashMap;
use std::fmt;
use std::sync::{Arc, Mutex};

use cranelift_codegen::ir::{
    AbiParam, FuncRef, InstBuilder, MemFlagsData, StackSlotData, StackSlotKind, Value, types,
};
use cranelift_codegen::settings::{self, Configurable};
use cranelift_frontend::{FunctionBuilder, FunctionBuilderContext};
use cranelift_jit::{JITBuilder, JITModule};
use cranelift_module::{FuncId, Linkage, Module, default_libcall_names};

use super::{Compiled, Evaluate, Op, R};
use crate::SymError;

/// Instructions per generated function: register allocation of one function is superlinear in its
/// length, so longer programs are split (module docs). 2000 instructions compile in about 1 ms.
pub const CHUNK_OPS: usize = 2000;

/// A chunk of generated code (safety argument 1 and 4).
type ChunkFn = unsafe extern "C" fn(*const f64, *mut f64, *mut f64);

extern "C" fn shim_sin(x: f64) -> f64 {
    crate::math::sin(x)
}
extern "C" fn shim_cos(x: f64) -> f64 {
    crate::math::cos(x)
}
extern "C" fn shim_tan(x: f64) -> f64 {
    x.tan()
}
extern "C" fn shim_exp(x: f64) -> f64 {
    x.exp()
}
extern "C" fn shim_ln(x: f64) -> f64 {
    x.ln()
}
extern "C" fn shim_powf(x: f64, e: f64) -> f64 {
    x.powf(e)
}
/// `(out[0], out[1]) = math::sin_cos(x)` (safety argument 3): on its own, like the interpreter's
/// out-of-line `sin_cos`, so both become the same single libm `sincos` call (same bits; no second
/// call layer in the generated code's path).
extern "C" fn shim_sin_cos(x: f64, out: *mut f64) {
    let (s, c) = crate::math::sin_cos(x);
    // SAFETY: `out` points to the 16-byte, 8-aligned stack slot of the caller (argument 3).
    unsafe {
        out.write(s);
        out.add(1).write(c);
    }
}

/// The module owning the code memory; frees it when the last [`NativeProgram`] sharing it drops
/// (safety argument 2).
struct Code(Mutex<Option<JITModule>>);

impl Drop for Code {
    fn drop(&mut self) {
        let module = match self.0.get_mut() {
            Ok(m) => m.take(),
            Err(poisoned) => poisoned.into_inner().take(),
        };
        if let Some(m) = module {
            // SAFETY: this is the last owner of the code (`Arc` dropped to zero), so no function
            // pointer into it can be called again (argument 2).
            unsafe { m.free_memory() };
        }
    }
}

/// A [`Compiled`] program as native machine code (Cranelift JIT; module docs): the same results as
/// the interpreter, bit for bit, at the speed of straight-line machine code.
///
/// `Send + Sync + Clone` (clones share the code). Scratch: [`Evaluate::scratch_len`] `f64`s, the
/// same length as the interpreter's workspace.
///
/// # Examples
/// ```
/// use brunovsky_sym::{compile, parse, Evaluate, NativeProgram, Symbol};
/// let x = Symbol::new("x");
/// let prog = compile(&[parse("sin(x)^2 + exp(x)/3").unwrap()], &[x]).unwrap();
/// let native = NativeProgram::new(&prog).unwrap();
/// let (mut s1, mut s2) = (vec![0.0; prog.workspace_len()], vec![0.0; native.scratch_len()]);
/// let (mut a, mut b) = ([0.0], [0.0]);
/// prog.eval(&[0.7], &mut s1, &mut a);
/// native.eval(&[0.7], &mut s2, &mut b);
/// assert_eq!(a[0].to_bits(), b[0].to_bits());
/// ```
#[derive(Clone)]
pub struct NativeProgram {
    chunks: Vec<ChunkFn>,
    n_inputs: usize,
    n_outputs: usize,
    n_regs: usize,
    n_ops: usize,
    _code: Arc<Code>,
}

impl fmt::Debug for NativeProgram {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("NativeProgram")
            .field("n_inputs", &self.n_inputs)
            .field("n_outputs", &self.n_outputs)
            .field("n_ops", &self.n_ops)
            .field("chunks", &self.chunks.len())
            .finish()
    }
}

fn jit_error(what: &str, e: impl fmt::Display) -> SymError {
    SymError::NativeCompile {
        what: what.to_string(),
        reason: e.to_string(),
    }
}

/// The imported shims, declared once per module.
struct Shims {
    unary: [FuncId; 5],
    powf: FuncId,
    sin_cos: FuncId,
}

const UNARY: [(&str, extern "C" fn(f64) -> f64); 5] = [
    ("brunovsky_sin", shim_sin),
    ("brunovsky_cos", shim_cos),
    ("brunovsky_tan", shim_tan),
    ("brunovsky_exp", shim_exp),
    ("brunovsky_ln", shim_ln),
];

impl NativeProgram {
    /// Translates `prog` to machine code for the host.
    ///
    /// # Errors
    /// [`SymError::NativeCompile`] when the host is not supported by Cranelift or code generation
    /// fails (the interpreter still evaluates `prog`; [`super::FastProgram`] falls back to it).
    pub fn new(prog: &Compiled) -> Result<Self, SymError> {
        let mut flags = settings::builder();
        // Cranelift's IR verifier checks what this module emits; the debug builds (every test)
        // run it, a release build skips it: it was 28 % of compile time (callgrind, 5 programs
        // of the 5-state trig chain)
        let verify = if cfg!(debug_assertions) { "true" } else { "false" };
        for (k, v) in [
            ("enable_verifier", verify),
            ("opt_level", "speed"),
            ("use_colocated_libcalls", "false"),
            ("is_pic", "false"),
        ] {
            flags
                .set(k, v)
                .map_err(|e| jit_error("setting Cranelift flags", e))?;
        }
        let isa = cranelift_native::builder()
            .map_err(|e| jit_error("detecting the host for Cranelift", e))?
            .finish(settings::Flags::new(flags))
            .map_err(|e| jit_error("building the Cranelift target", e))?;
        let mut jb = JITBuilder::with_isa(isa, default_libcall_names());
        for (name, f) in UNARY {
            jb.symbol(name, f as *const u8);
        }
        jb.symbol("brunovsky_powf", shim_powf as *const u8);
        jb.symbol("brunovsky_sin_cos", shim_sin_cos as *const u8);
        let mut module = JITModule::new(jb);
        let ptr = module.target_config().pointer_type();

        let mut sig1 = module.make_signature();
        sig1.params.push(AbiParam::new(types::F64));
        sig1.returns.push(AbiParam::new(types::F64));
        let mut sig2 = module.make_signature();
        sig2.params.push(AbiParam::new(types::F64));
        sig2.params.push(AbiParam::new(types::F64));
        sig2.returns.push(AbiParam::new(types::F64));
        let mut sig_sc = module.make_signature();
        sig_sc.params.push(AbiParam::new(types::F64));
        sig_sc.params.push(AbiParam::new(ptr));
        let declare = |m: &mut JITModule, name: &str, sig| {
            m.declare_function(name, Linkage::Import, sig)
                .map_err(|e| jit_error("declaring a math shim", e))
        };
        let mut unary = Vec::with_capacity(5);
        for (name, _) in UNARY {
            unary.push(declare(&mut module, name, &sig1)?);
        }
        let shims = Shims {
            unary: [unary[0], unary[1], unary[2], unary[3], unary[4]],
            powf: declare(&mut module, "brunovsky_powf", &sig2)?,
            sin_cos: declare(&mut module, "brunovsky_sin_cos", &sig_sc)?,
        };

        let mut sig = module.make_signature();
        for _ in 0..3 {
            sig.params.push(AbiParam::new(ptr));
        }

        let ops = calls_first(&prog.ops);
        let n_chunks = ops.len().div_ceil(CHUNK_OPS).max(1);
        let chunk_of = |i: usize| i / CHUNK_OPS;
        // the last chunk reading each register (outputs are read by the last chunk)
        let mut last_read = vec![0usize; prog.n_regs];
        for (i, op) in ops.iter().enumerate() {
            for_each_read(op, |r| last_read[r as usize] = chunk_of(i));
        }
        for &r in &prog.outputs {
            last_read[r as usize] = n_chunks - 1;
        }

        let cfg = module.target_config();
        let mut ctx = module.make_context();
        let mut fctx = FunctionBuilderContext::new();
        let mut ids = Vec::with_capacity(n_chunks);
        let mut vals: Vec<Option<Value>> = vec![None; prog.n_regs];
        for c in 0..n_chunks {
            let id = module
                .declare_anonymous_function(&sig)
                .map_err(|e| jit_error("declaring a chunk", e))?;
            ctx.func.signature = sig.clone();
            {
                let mut b = FunctionBuilder::new(&mut ctx.func, &mut fctx);
                let block = b.create_block();
                b.append_block_params_for_function_params(block);
                b.switch_to_block(block);
                let params = b.block_params(block).to_vec();
                let mut em = Emitter {
                    b,
                    vals: &mut vals,
                    n_inputs: prog.n_inputs,
                    inputs: params[0],
                    scratch: params[1],
                    refs: HashMap::new(),
                    ptr,
                    loaded: Vec::new(),
                };
                let lo = c * CHUNK_OPS;
                let hi = ((c + 1) * CHUNK_OPS).min(ops.len());
                for op in &ops[lo..hi] {
                    em.op(op, &shims, &mut module);
                    for_each_write(op, |r| {
                        if last_read[r as usize] > c {
                            let v = em.get(r);
                            em.b.ins().store(MemFlagsData::trusted(), v, em.scratch, off(r));
                        }
                    });
                }
                if c == n_chunks - 1 {
                    // outputs in pairs as one 16-byte store (`out` is only 8-aligned: an
                    // unaligned store): a caller that copies the result with 16-byte loads
                    // (an SVector returned by value) then reads what one store wrote, so the
                    // load is forwarded from the store buffer instead of stalling on two
                    // 8-byte stores (same bits either way)
                    let pair = MemFlagsData::new().with_notrap();
                    let mut i = 0;
                    while i < prog.outputs.len() {
                        let v = em.get(prog.outputs[i]);
                        if i + 1 < prog.outputs.len() {
                            let w = em.get(prog.outputs[i + 1]);
                            let lo = em.b.ins().scalar_to_vector(types::F64X2, v);
                            let both = em.b.ins().insertlane(lo, w, 1);
                            em.b.ins().store(pair, both, params[2], off(i as R));
                            i += 2;
                        } else {
                            em.b.ins()
                                .store(MemFlagsData::trusted(), v, params[2], off(i as R));
                            i += 1;
                        }
                    }
                }
                em.b.ins().return_(&[]);
                em.b.seal_all_blocks();
                em.b.finalize(cfg);
            }
            vals.iter_mut().for_each(|v| *v = None);
            module
                .define_function(id, &mut ctx)
                .map_err(|e| jit_error("generating code", e))?;
            module.clear_context(&mut ctx);
            ids.push(id);
        }
        module
            .finalize_definitions()
            .map_err(|e| jit_error("linking the generated code", e))?;
        let chunks = ids
            .iter()
            .map(|&id| {
                let p = module.get_finalized_function(id);
                // SAFETY: `p` is the finalized code of a function declared with `sig`, i.e.
                // `ChunkFn` (argument 4); the module owning it lives in `_code` (argument 2).
                unsafe { std::mem::transmute::<*const u8, ChunkFn>(p) }
            })
            .collect();
        Ok(Self {
            chunks,
            n_inputs: prog.n_inputs,
            n_outputs: prog.outputs.len(),
            n_regs: prog.n_regs,
            n_ops: prog.ops.len(),
            _code: Arc::new(Code(Mutex::new(Some(module)))),
        })
    }

    /// Number of generated functions (`ceil(n_ops / CHUNK_OPS)`, at least 1).
    pub fn n_chunks(&self) -> usize {
        self.chunks.len()
    }

    /// Whether [`NativeProgram::eval_without_scratch`] applies: a program of one chunk
    /// (at most 2000 instructions) keeps every register in machine registers or its own
    /// stack frame and never touches the scratch.
    pub fn needs_scratch(&self) -> bool {
        self.chunks.len() > 1
    }

    /// The entry of a one-chunk program, for [`super::FastProgram::call`] (safety argument 6).
    pub(super) fn direct(&self) -> Option<Direct> {
        (self.chunks.len() == 1).then(|| Direct {
            f: self.chunks[0],
            n_inputs: self.n_inputs,
            n_outputs: self.n_outputs,
        })
    }

    /// $y = F(x)$ into `out` with no scratch at all (one indirect call; the fastest way to
    /// evaluate a small program once). Same results as [`Evaluate::eval`], bit for bit.
    ///
    /// # Panics
    /// If [`NativeProgram::needs_scratch`] (several chunks), `inputs.len() != n_inputs()` or
    /// `out.len() != n_outputs()`.
    #[track_caller]
    #[inline]
    pub fn eval_without_scratch(&self, inputs: &[f64], out: &mut [f64]) {
        assert!(
            inputs.len() == self.n_inputs && out.len() == self.n_outputs && self.chunks.len() == 1,
            "NativeProgram::eval_without_scratch: {} inputs, {} outputs for a program of {} \
             inputs, {} outputs and {} chunks (one chunk needed)",
            inputs.len(),
            out.len(),
            self.n_inputs,
            self.n_outputs,
            self.chunks.len()
        );
        // SAFETY: lengths checked above; a single chunk never dereferences the scratch pointer
        // (argument 5); the code is alive while `self` is (argument 2).
        unsafe {
            (self.chunks[0])(
                inputs.as_ptr(),
                std::ptr::NonNull::<f64>::dangling().as_ptr(),
                out.as_mut_ptr(),
            )
        };
    }
}

impl Evaluate for NativeProgram {
    fn n_inputs(&self) -> usize {
        self.n_inputs
    }
    fn n_outputs(&self) -> usize {
        self.n_outputs
    }
    fn scratch_len(&self) -> usize {
        self.n_regs
    }
    #[track_caller]
    fn eval(&self, inputs: &[f64], scratch: &mut [f64], out: &mut [f64]) {
        assert_eq!(
            inputs.len(),
            self.n_inputs,
            "NativeProgram::eval: inputs has the wrong length"
        );
        assert_eq!(
            scratch.len(),
            self.n_regs,
            "NativeProgram::eval: scratch has the wrong length"
        );
        assert_eq!(
            out.len(),
            self.n_outputs,
            "NativeProgram::eval: out has the wrong length"
        );
        for f in &self.chunks {
            // SAFETY: lengths checked above; the generated code accesses only these bounds
            // (argument 1) and is alive while `self` is (argument 2).
            unsafe { f(inputs.as_ptr(), scratch.as_mut_ptr(), out.as_mut_ptr()) };
        }
    }
}

/// `ops` with every call (`sin`, `cos`, `sin_cos`, `tan`, `exp`, `ln`, `powf`) moved up to just
/// after the instruction defining its argument (to the start when the argument is an input), the
/// other instructions in their order: a valid order (each argument is still defined before its
/// readers, and every reader of a call's result came after the call) computing the same values.
/// Every floating-point register is clobbered by a call, so a value live across one is spilled and
/// reloaded; calls early leave few values live across them (the inputs are loaded afterwards, from
/// the input slice). Stable sort on `2 i + 2` for instruction `i`, `2 j + 3` for a call whose
/// argument instruction `j` defines (`1` for an input argument).
fn calls_first(ops: &[Op]) -> Vec<Op> {
    let mut def = HashMap::new();
    for (i, op) in ops.iter().enumerate() {
        for_each_write(op, |r| {
            def.insert(r, i);
        });
    }
    let call_arg = |op: &Op| match *op {
        Op::Sin { a, .. }
        | Op::Cos { a, .. }
        | Op::SinCos { a, .. }
        | Op::Tan { a, .. }
        | Op::Exp { a, .. }
        | Op::Ln { a, .. }
        | Op::Powf { a, .. } => Some(a),
        _ => None,
    };
    let mut keyed: Vec<(usize, Op)> = ops
        .iter()
        .enumerate()
        .map(|(i, op)| {
            let key = match call_arg(op) {
                Some(a) => def.get(&a).map_or(1, |&j| 2 * j + 3),
                None => 2 * i + 2,
            };
            (key, *op)
        })
        .collect();
    keyed.sort_by_key(|&(k, _)| k);
    keyed.into_iter().map(|(_, op)| op).collect()
}

/// The code of a one-chunk [`NativeProgram`] with its sizes (safety argument 6): the shortest
/// path from a caller into the generated code.
#[derive(Clone, Copy)]
pub(super) struct Direct {
    f: ChunkFn,
    n_inputs: usize,
    n_outputs: usize,
}

impl fmt::Debug for Direct {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Direct")
            .field("n_inputs", &self.n_inputs)
            .field("n_outputs", &self.n_outputs)
            .finish_non_exhaustive()
    }
}

impl Direct {
    /// $y = F(x)$ into `out`.
    ///
    /// # Panics
    /// If `inputs.len() != n_inputs` or `out.len() != n_outputs`.
    #[track_caller]
    #[inline]
    pub(super) fn call(&self, inputs: &[f64], out: &mut [f64]) {
        assert!(
            inputs.len() == self.n_inputs && out.len() == self.n_outputs,
            "FastProgram::call: {} inputs and {} outputs for a program of {} inputs and {} outputs",
            inputs.len(),
            out.len(),
            self.n_inputs,
            self.n_outputs
        );
        // SAFETY: lengths checked above; one chunk never dereferences the scratch pointer
        // (argument 5); the code is alive while the FastProgram holding `self` is (argument 6).
        unsafe {
            (self.f)(
                inputs.as_ptr(),
                std::ptr::NonNull::<f64>::dangling().as_ptr(),
                out.as_mut_ptr(),
            )
        };
    }
}

/// Byte offset of slot `r` of an `f64` slice.
fn off(r: R) -> i32 {
    (r as i64 * 8) as i32
}

fn for_each_read(op: &Op, mut f: impl FnMut(R)) {
    match *op {
        Op::Const { .. } => {}
        Op::Add { a, b, .. }
        | Op::Sub { a, b, .. }
        | Op::MulAdd { a, b, .. }
        | Op::Mul { a, b, .. }
        | Op::Div { a, b, .. } => {
            f(a);
            f(b);
        }
        Op::AddC { a, .. }
        | Op::MulC { a, .. }
        | Op::CDiv { a, .. }
        | Op::Neg { a, .. }
        | Op::Sqrt { a, .. }
        | Op::Powf { a, .. }
        | Op::Sin { a, .. }
        | Op::Cos { a, .. }
        | Op::SinCos { a, .. }
        | Op::Tan { a, .. }
        | Op::Exp { a, .. }
        | Op::Ln { a, .. }
        | Op::Abs { a, .. } => f(a),
    }
}

fn for_each_write(op: &Op, mut f: impl FnMut(R)) {
    match *op {
        Op::SinCos { s, c, .. } => {
            f(s);
            f(c);
        }
        Op::Const { dst, .. }
        | Op::Add { dst, .. }
        | Op::Sub { dst, .. }
        | Op::MulAdd { dst, .. }
        | Op::AddC { dst, .. }
        | Op::Mul { dst, .. }
        | Op::MulC { dst, .. }
        | Op::Div { dst, .. }
        | Op::CDiv { dst, .. }
        | Op::Neg { dst, .. }
        | Op::Sqrt { dst, .. }
        | Op::Powf { dst, .. }
        | Op::Sin { dst, .. }
        | Op::Cos { dst, .. }
        | Op::Tan { dst, .. }
        | Op::Exp { dst, .. }
        | Op::Ln { dst, .. }
        | Op::Abs { dst, .. } => f(dst),
    }
}

/// Emits the instructions of one chunk.
struct Emitter<'a> {
    b: FunctionBuilder<'a>,
    vals: &'a mut Vec<Option<Value>>,
    n_inputs: usize,
    inputs: Value,
    scratch: Value,
    refs: HashMap<FuncId, FuncRef>,
    ptr: types::Type,
    /// Registers whose value was loaded from the inputs or the scratch since the last call.
    loaded: Vec<R>,
}

impl Emitter<'_> {
    /// The SSA value of register `r`: defined in this chunk, or loaded from the inputs (an input
    /// register) or from the scratch (stored there by an earlier chunk).
    fn get(&mut self, r: R) -> Value {
        if let Some(v) = self.vals[r as usize] {
            return v;
        }
        // the inputs are read-only for the whole call; the scratch holds earlier chunks' values
        let (base, flags) = if (r as usize) < self.n_inputs {
            (self.inputs, MemFlagsData::trusted().with_readonly())
        } else {
            (self.scratch, MemFlagsData::trusted())
        };
        let v = self.b.ins().load(types::F64, flags, base, off(r));
        self.vals[r as usize] = Some(v);
        self.loaded.push(r);
        v
    }

    /// After a call: forget the values loaded from memory, so that a later reader loads them
    /// again (one load) instead of keeping them across the call (a spill and a reload: every
    /// floating-point register is clobbered by the call).
    fn forget_loaded(&mut self) {
        for r in self.loaded.drain(..) {
            self.vals[r as usize] = None;
        }
    }

    fn set(&mut self, r: R, v: Value) {
        self.vals[r as usize] = Some(v);
    }

    fn callee(&mut self, id: FuncId, module: &mut JITModule) -> FuncRef {
        *self
            .refs
            .entry(id)
            .or_insert_with(|| module.declare_func_in_func(id, self.b.func))
    }

    fn call1(&mut self, id: FuncId, a: R, module: &mut JITModule) -> Value {
        let f = self.callee(id, module);
        let x = self.get(a);
        let call = self.b.ins().call(f, &[x]);
        self.forget_loaded();
        self.b.inst_results(call)[0]
    }

    fn op(&mut self, op: &Op, shims: &Shims, module: &mut JITModule) {
        match *op {
            Op::Const { dst, v } => {
                let v = self.b.ins().f64const(v);
                self.set(dst, v);
            }
            Op::Add { dst, a, b } => {
                let (x, y) = (self.get(a), self.get(b));
                let v = self.b.ins().fadd(x, y);
                self.set(dst, v);
            }
            Op::Sub { dst, a, b } => {
                let (x, y) = (self.get(a), self.get(b));
                let v = self.b.ins().fsub(x, y);
                self.set(dst, v);
            }
            Op::MulAdd { dst, a, b, c } => {
                // a + c*b: the product rounded, then the sum (no fused multiply-add)
                let (x, y) = (self.get(a), self.get(b));
                // the constant second: x64 reads it from the constant pool as a memory operand
                // (a product is the same IEEE value in either order; `c` is never NaN)
                let k = self.b.ins().f64const(c);
                let p = self.b.ins().fmul(y, k);
                let v = self.b.ins().fadd(x, p);
                self.set(dst, v);
            }
            Op::AddC { dst, a, c } => {
                let x = self.get(a);
                let k = self.b.ins().f64const(c);
                let v = self.b.ins().fadd(x, k);
                self.set(dst, v);
            }
            Op::Mul { dst, a, b } => {
                let (x, y) = (self.get(a), self.get(b));
                let v = self.b.ins().fmul(x, y);
                self.set(dst, v);
            }
            Op::MulC { dst, a, c } => {
                let x = self.get(a);
                let k = self.b.ins().f64const(c);
                let v = self.b.ins().fmul(x, k);
                self.set(dst, v);
            }
            Op::Div { dst, a, b } => {
                let (x, y) = (self.get(a), self.get(b));
                let v = self.b.ins().fdiv(x, y);
                self.set(dst, v);
            }
            Op::CDiv { dst, a, c } => {
                let x = self.get(a);
                let k = self.b.ins().f64const(c);
                let v = self.b.ins().fdiv(k, x);
                self.set(dst, v);
            }
            Op::Neg { dst, a } => {
                let x = self.get(a);
                let v = self.b.ins().fneg(x);
                self.set(dst, v);
            }
            Op::Abs { dst, a } => {
                let x = self.get(a);
                let v = self.b.ins().fabs(x);
                self.set(dst, v);
            }
            Op::Sqrt { dst, a } => {
                // IEEE square root, correctly rounded as `f64::sqrt`
                let x = self.get(a);
                let v = self.b.ins().sqrt(x);
                self.set(dst, v);
            }
            Op::Powf { dst, a, e } => {
                let f = self.callee(shims.powf, module);
                let x = self.get(a);
                let k = self.b.ins().f64const(e);
                let call = self.b.ins().call(f, &[x, k]);
                self.forget_loaded();
                let v = self.b.inst_results(call)[0];
                self.set(dst, v);
            }
            Op::Sin { dst, a } => {
                let v = self.call1(shims.unary[0], a, module);
                self.set(dst, v);
            }
            Op::Cos { dst, a } => {
                let v = self.call1(shims.unary[1], a, module);
                self.set(dst, v);
            }
            Op::Tan { dst, a } => {
                let v = self.call1(shims.unary[2], a, module);
                self.set(dst, v);
            }
            Op::Exp { dst, a } => {
                let v = self.call1(shims.unary[3], a, module);
                self.set(dst, v);
            }
            Op::Ln { dst, a } => {
                let v = self.call1(shims.unary[4], a, module);
                self.set(dst, v);
            }
            Op::SinCos { s, c, a } => {
                let f = self.callee(shims.sin_cos, module);
                let slot =
                    self.b
                        .create_sized_stack_slot(StackSlotData::new(StackSlotKind::ExplicitSlot, 16, 3));
                let x = self.get(a);
                let addr = self.b.ins().stack_addr(self.ptr, slot, 0);
                self.b.ins().call(f, &[x, addr]);
                self.forget_loaded();
                let sv = self.b.ins().stack_load(self.ptr, types::F64, slot, 0);
                let cv = self.b.ins().stack_load(self.ptr, types::F64, slot, 8);
                self.set(s, sv);
                self.set(c, cv);
            }
        }
    }
}
