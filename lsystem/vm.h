#pragma once
/// Internal: the expression machine (runs Program code) and the counter-based random stream.

#include <cmath>
#include <cstdint>

#include "lsystem/grammar.h"

namespace sylva::lsys {

/// SplitMix64's finaliser: a bijective 64-bit mix (Steele, Lea, Flood 2014).
inline uint64_t mix64(uint64_t z) {
    z += 0x9e3779b97f4a7c15ull;
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    return z ^ (z >> 31);
}

/// Random stream keyed by (seed, step, phase, module index): the numbers a module sees do not
/// depend on how the string is split between threads, nor on the standard library.
struct RandomStream {
    uint64_t key = 0;
    uint64_t counter = 0;

    static uint64_t makeKey(uint64_t seed, uint64_t step, uint64_t phase, uint64_t index) {
        return mix64(mix64(mix64(seed ^ (phase << 56)) ^ step) ^ index);
    }
    /// Uniform in [0, 1), 53 random bits.
    double uniform() {
        uint64_t bits = mix64(key ^ mix64(++counter));
        return static_cast<double>(bits >> 11) * 0x1.0p-53;
    }
    /// Normal with the given mean and standard deviation (Box-Muller).
    double normal(double mean, double sd) {
        double u1 = 1.0 - uniform();  // (0, 1]
        double u2 = uniform();
        return mean + sd * std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * M_PI * u2);
    }
};

/// A seed from a grammar's number: whole values keep their meaning (`seed: 42`), anything a
/// 64-bit integer cannot hold (huge, infinite, NaN) is mixed from its bits instead of being
/// cast, which would be undefined behaviour.
inline uint64_t seedFromNumber(double v) {
    if (std::isfinite(v) && v >= -9.2e18 && v <= 9.2e18)
        return static_cast<uint64_t>(static_cast<int64_t>(v));
    uint64_t bits = 0;
    static_assert(sizeof bits == sizeof v);
    __builtin_memcpy(&bits, &v, sizeof bits);
    return mix64(bits);
}

/// What code may touch while it runs.
struct EvalEnv {
    const double* consts = nullptr;
    double* globals = nullptr;
    RandomStream rng;
    uint64_t* seed = nullptr;   ///< where srand() stores a new seed (control blocks)
    uint64_t loopBudget = 10'000'000;  ///< backward jumps allowed before giving up
    bool loopLimitHit = false;
};

inline constexpr double kDegToRad = M_PI / 180.0;

/// Evaluates a builtin function on `argc` arguments at `a`.
inline double callBuiltin(Builtin f, const double* a, int argc, EvalEnv& env) {
    switch (f) {
        case Builtin::Sin: return std::sin(a[0] * kDegToRad);
        case Builtin::Cos: return std::cos(a[0] * kDegToRad);
        case Builtin::Tan: return std::tan(a[0] * kDegToRad);
        case Builtin::Asin: return std::asin(a[0]) / kDegToRad;
        case Builtin::Acos: return std::acos(a[0]) / kDegToRad;
        // cpfg manual 5.1: atan(x,y) is the arctangent of y/x, in [-90, 90] degrees.
        case Builtin::Atan: return std::atan(argc == 2 ? a[1] / a[0] : a[0]) / kDegToRad;
        case Builtin::Atan2: return std::atan2(a[0], a[1]) / kDegToRad;
        case Builtin::Exp: return std::exp(a[0]);
        case Builtin::Log: return std::log(a[0]);
        case Builtin::Sqrt: return std::sqrt(a[0]);
        case Builtin::Fabs: return std::fabs(a[0]);
        case Builtin::Floor: return std::floor(a[0]);
        case Builtin::Ceil: return std::ceil(a[0]);
        case Builtin::Trunc: return std::trunc(a[0]);
        case Builtin::Sign: return a[0] > 0 ? 1.0 : (a[0] < 0 ? -1.0 : 0.0);
        case Builtin::Min: return a[0] < a[1] ? a[0] : a[1];
        case Builtin::Max: return a[0] > a[1] ? a[0] : a[1];
        case Builtin::Ran: return env.rng.uniform() * a[0];
        case Builtin::Nran: return env.rng.normal(a[0], a[1]);
        case Builtin::Srand: {
            uint64_t s = seedFromNumber(a[0]);
            if (env.seed != nullptr) *env.seed = s;
            env.rng.key = mix64(s);
            env.rng.counter = 0;
            return 0.0;
        }
    }
    return 0.0;
}

/// Runs the code at `ref` with the variable frame `frame`. An expression returns its value; a
/// block returns 0. Never fails: errors show as NaN or infinity (checked by the caller) or as
/// env.loopLimitHit.
inline double execute(const Instr* code, CodeRef ref, double* frame, EvalEnv& env) {
    double stackBuf[256];
    double* sp = stackBuf;  // points one past the top
    uint32_t pc = ref.begin;
    for (;;) {
        const Instr& in = code[pc++];
        switch (in.op) {
            case Op::Const: *sp++ = env.consts[in.arg]; break;
            case Op::Load: *sp++ = frame[in.arg]; break;
            case Op::Store: frame[in.arg] = *--sp; break;
            case Op::LoadGlobal: *sp++ = env.globals[in.arg]; break;
            case Op::StoreGlobal: env.globals[in.arg] = *--sp; break;
            case Op::Neg: sp[-1] = -sp[-1]; break;
            case Op::Not: sp[-1] = sp[-1] == 0.0 ? 1.0 : 0.0; break;
            case Op::Add: --sp; sp[-1] += sp[0]; break;
            case Op::Sub: --sp; sp[-1] -= sp[0]; break;
            case Op::Mul: --sp; sp[-1] *= sp[0]; break;
            case Op::Div: --sp; sp[-1] /= sp[0]; break;
            case Op::Mod: --sp; sp[-1] = std::fmod(sp[-1], sp[0]); break;
            case Op::Pow: --sp; sp[-1] = std::pow(sp[-1], sp[0]); break;
            case Op::Lt: --sp; sp[-1] = sp[-1] < sp[0] ? 1.0 : 0.0; break;
            case Op::Le: --sp; sp[-1] = sp[-1] <= sp[0] ? 1.0 : 0.0; break;
            case Op::Gt: --sp; sp[-1] = sp[-1] > sp[0] ? 1.0 : 0.0; break;
            case Op::Ge: --sp; sp[-1] = sp[-1] >= sp[0] ? 1.0 : 0.0; break;
            case Op::Eq: --sp; sp[-1] = sp[-1] == sp[0] ? 1.0 : 0.0; break;
            case Op::Ne: --sp; sp[-1] = sp[-1] != sp[0] ? 1.0 : 0.0; break;
            case Op::Bool: sp[-1] = sp[-1] != 0.0 ? 1.0 : 0.0; break;
            case Op::Jump:
                if (static_cast<uint32_t>(in.arg) < pc) {
                    if (env.loopBudget == 0) {
                        env.loopLimitHit = true;
                        return std::nan("");
                    }
                    --env.loopBudget;
                }
                pc = static_cast<uint32_t>(in.arg);
                break;
            case Op::JumpIfFalse:
                if (*--sp == 0.0) pc = static_cast<uint32_t>(in.arg);
                break;
            case Op::Call:
                sp -= in.argc;
                *sp = callBuiltin(static_cast<Builtin>(in.arg), sp, in.argc, env);
                ++sp;
                break;
            case Op::Pop: --sp; break;
            case Op::Return: return sp > stackBuf ? sp[-1] : 0.0;
        }
    }
}

}  // namespace sylva::lsys
