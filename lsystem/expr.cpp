#include "lsystem/expr.h"

#include <fmt/format.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <cstring>

#include "lsystem/chars.h"
#include "lsystem/limits.h"
#include "lsystem/vm.h"

namespace sylva::lsys {

namespace {

struct BuiltinInfo {
    const char* name;
    Builtin id;
    int minArgs;
    int maxArgs;
    bool random;
};

constexpr BuiltinInfo kBuiltins[] = {
    {"sin", Builtin::Sin, 1, 1, false},     {"cos", Builtin::Cos, 1, 1, false},
    {"tan", Builtin::Tan, 1, 1, false},     {"asin", Builtin::Asin, 1, 1, false},
    {"acos", Builtin::Acos, 1, 1, false},   {"atan", Builtin::Atan, 1, 2, false},
    {"atan2", Builtin::Atan2, 2, 2, false}, {"exp", Builtin::Exp, 1, 1, false},
    {"log", Builtin::Log, 1, 1, false},     {"sqrt", Builtin::Sqrt, 1, 1, false},
    {"fabs", Builtin::Fabs, 1, 1, false},   {"floor", Builtin::Floor, 1, 1, false},
    {"ceil", Builtin::Ceil, 1, 1, false},   {"trunc", Builtin::Trunc, 1, 1, false},
    {"sign", Builtin::Sign, 1, 1, false},   {"min", Builtin::Min, 2, 2, false},
    {"max", Builtin::Max, 2, 2, false},     {"ran", Builtin::Ran, 1, 1, true},
    {"nran", Builtin::Nran, 2, 2, true},    {"srand", Builtin::Srand, 1, 1, true},
};

const BuiltinInfo* findBuiltin(std::string_view name) {
    for (const BuiltinInfo& b : kBuiltins)
        if (name == b.name) return &b;
    return nullptr;
}

enum class TokKind { Number, Ident, Punct, String, End, Bad };

struct Token {
    TokKind kind = TokKind::End;
    size_t pos = 0;  // index into Source::text
    std::string_view text;
    double number = 0;
    bool outOfRange = false;  // a number literal larger than the largest double
};

class Lexer {
  public:
    explicit Lexer(Span span) : span_(span), pos_(span.begin) { advance(); }

    const Token& peek() const { return tok_; }
    Token next() {
        Token t = tok_;
        advance();
        return t;
    }
    bool is(std::string_view p) const { return tok_.kind == TokKind::Punct && tok_.text == p; }
    bool isIdent(std::string_view p) const { return tok_.kind == TokKind::Ident && tok_.text == p; }
    /// Looks one token past the current one without consuming (for `name =` versus `name ==`).
    Token peekSecond() const {
        Lexer copy = *this;
        copy.advance();
        return copy.tok_;
    }

  private:
    void advance() {
        const std::string& s = span_.src->text;
        while (pos_ < span_.end &&
               (s[pos_] == ' ' || s[pos_] == '\t' || s[pos_] == '\n' || s[pos_] == '\r'))
            ++pos_;
        tok_ = Token{};
        tok_.pos = pos_;
        if (pos_ >= span_.end) {
            tok_.kind = TokKind::End;
            return;
        }
        char c = s[pos_];
        size_t b = pos_;
        if (isDigit(c) || (c == '.' && pos_ + 1 < span_.end && isDigit(s[pos_ + 1]))) {
            size_t e = b;
            while (e < span_.end && isDigit(s[e])) ++e;
            if (e < span_.end && s[e] == '.') {
                ++e;
                while (e < span_.end && isDigit(s[e])) ++e;
            }
            if (e < span_.end && (s[e] == 'e' || s[e] == 'E')) {
                size_t f = e + 1;
                if (f < span_.end && (s[f] == '+' || s[f] == '-')) ++f;
                if (f < span_.end && isDigit(s[f])) {
                    while (f < span_.end && isDigit(s[f])) ++f;
                    e = f;
                }
            }
            double v = 0;
            auto [end, ec] = std::from_chars(s.data() + b, s.data() + e, v);
            (void)end;
            if (ec == std::errc::result_out_of_range) {
                // Too large is an error (no literal becomes infinity or 0); too small to be
                // told from 0 is 0 or the nearest subnormal, as strtod reads it.
                v = std::strtod(std::string(s, b, e - b).c_str(), nullptr);
                tok_.outOfRange = std::isinf(v);
            }
            tok_.kind = TokKind::Number;
            tok_.number = v;
            tok_.text = std::string_view(s).substr(b, e - b);
            pos_ = e;
            return;
        }
        if (isIdentStart(c)) {
            size_t e = b;
            while (e < span_.end && isIdentChar(s[e])) ++e;
            tok_.kind = TokKind::Ident;
            tok_.text = std::string_view(s).substr(b, e - b);
            pos_ = e;
            return;
        }
        if (c == '"') {
            size_t e = b + 1;
            while (e < span_.end && s[e] != '"') ++e;
            tok_.kind = TokKind::String;
            tok_.text = std::string_view(s).substr(b, std::min(e + 1, span_.end) - b);
            pos_ = std::min(e + 1, span_.end);
            return;
        }
        static const char* two[] = {"<=", ">=", "==", "!=", "&&", "||"};
        if (pos_ + 1 < span_.end) {
            for (const char* t : two) {
                if (s[pos_] == t[0] && s[pos_ + 1] == t[1]) {
                    tok_.kind = TokKind::Punct;
                    tok_.text = std::string_view(s).substr(b, 2);
                    pos_ += 2;
                    return;
                }
            }
        }
        if (std::strchr("+-*/%^()<>!?:,;={}", c) != nullptr) {
            tok_.kind = TokKind::Punct;
            tok_.text = std::string_view(s).substr(b, 1);
            pos_ += 1;
            return;
        }
        tok_.kind = TokKind::Bad;
        tok_.text = characterAt(std::string_view(s).substr(0, span_.end), b);
        pos_ += tok_.text.size();
    }

    Span span_;
    size_t pos_;
    Token tok_;
};

/// Recursive-descent parser that emits bytecode as it goes (one pass, no tree).
class CodeGen {
  public:
    CodeGen(Program& program, DiagnosticSink& sink, Span span, Scope& scope,
            ConstantIndex& constants)
        : prog_(program),
          sink_(sink),
          span_(span),
          scope_(scope),
          lex_(span),
          constants_(constants) {}

    bool failed() const { return failed_; }
    uint32_t maxDepth() const { return maxDepth_; }

    /// Counts one level of recursion (a sub-expression, an operand of a prefix operator or
    /// '^', a branch of '?:', a statement inside a block) for as long as it lives. Past
    /// kMaxNesting it reports the limit at the current token instead of recursing further, so
    /// that hostile input cannot overflow the stack.
    class Nesting {
      public:
        explicit Nesting(CodeGen& gen) : gen_(gen) {
            if (++gen_.nesting_ > kMaxNesting && !gen_.failed_)
                gen_.error(gen_.lex_.peek().pos,
                           fmt::format("expressions and blocks nested more than {} levels deep "
                                       "(the nesting limit)",
                                       kMaxNesting));
        }
        ~Nesting() { --gen_.nesting_; }
        Nesting(const Nesting&) = delete;
        Nesting& operator=(const Nesting&) = delete;
        bool ok() const { return !gen_.failed_; }

      private:
        CodeGen& gen_;
    };
    Lexer& lexer() { return lex_; }

    void error(size_t pos, std::string msg) {
        if (failed_) return;  // one error per expression: the rest would be noise
        failed_ = true;
        sink_.error(span_.loc(pos), std::move(msg));
    }

    size_t emit(Op op, int32_t arg = 0, uint8_t argc = 0, size_t pos = 0) {
        Instr in;
        in.op = op;
        in.arg = arg;
        in.argc = argc;
        prog_.code.push_back(in);
        prog_.locs.push_back(span_.loc(pos ? pos : span_.begin));
        switch (op) {
            case Op::Const:
            case Op::Load:
            case Op::LoadGlobal:
                push(1);
                break;
            case Op::Store:
            case Op::StoreGlobal:
            case Op::Pop:
            case Op::JumpIfFalse:
            case Op::Add:
            case Op::Sub:
            case Op::Mul:
            case Op::Div:
            case Op::Mod:
            case Op::Pow:
            case Op::Lt:
            case Op::Le:
            case Op::Gt:
            case Op::Ge:
            case Op::Eq:
            case Op::Ne:
                depth_ -= 1;
                break;
            case Op::Call:
                depth_ -= static_cast<int>(argc) - 1;
                push(0);
                break;
            default:
                break;
        }
        return prog_.code.size() - 1;
    }
    // Each distinct constant (by its bits: 0 and -0 differ) is stored once; a hash lookup, so
    // that a grammar of a million different numbers compiles in linear time.
    void emitConst(double v, size_t pos) {
        uint64_t bits = 0;
        std::memcpy(&bits, &v, sizeof v);
        auto [it, added] = constants_.emplace(bits, static_cast<uint32_t>(prog_.consts.size()));
        if (added) prog_.consts.push_back(v);
        emit(Op::Const, static_cast<int32_t>(it->second), 0, pos);
    }
    void patch(size_t at) { prog_.code[at].arg = static_cast<int32_t>(prog_.code.size()); }

    // expression := ternary
    void expression() { ternary(); }

    void ternary() {
        orExpr();
        if (lex_.is("?") && !failed_) {
            Nesting nest(*this);
            if (!nest.ok()) return;
            size_t qpos = lex_.next().pos;
            size_t jf = emit(Op::JumpIfFalse, 0, 0, qpos);
            int d = depth_;
            ternary();
            if (!lex_.is(":")) {
                error(lex_.peek().pos, "expected ':' in conditional expression");
                return;
            }
            lex_.next();
            size_t jend = emit(Op::Jump);
            patch(jf);
            depth_ = d;
            ternary();
            patch(jend);
        }
    }

    void orExpr() {
        andExpr();
        while (lex_.is("||") && !failed_) {
            size_t pos = lex_.next().pos;
            size_t jf = emit(Op::JumpIfFalse, 0, 0, pos);
            emitConst(1.0, pos);
            size_t jend = emit(Op::Jump);
            patch(jf);
            depth_ -= 1;
            andExpr();
            emit(Op::Bool);
            patch(jend);
        }
    }

    void andExpr() {
        equality();
        while (lex_.is("&&") && !failed_) {
            size_t pos = lex_.next().pos;
            size_t jf = emit(Op::JumpIfFalse, 0, 0, pos);
            equality();
            emit(Op::Bool);
            size_t jend = emit(Op::Jump);
            patch(jf);
            depth_ -= 1;
            emitConst(0.0, pos);
            patch(jend);
        }
    }

    // The left-associative binary levels, loosest first: each parses the next tighter level
    // and folds its operators left to right.
    struct BinaryOp {
        std::string_view token;
        Op op;
    };
    template <size_t N>
    void binaryLevel(const BinaryOp (&ops)[N], void (CodeGen::*next)()) {
        (this->*next)();
        while (!failed_) {
            const BinaryOp* hit = nullptr;
            for (const BinaryOp& b : ops)
                if (lex_.is(b.token)) {
                    hit = &b;
                    break;
                }
            if (hit == nullptr) return;
            size_t p = lex_.next().pos;
            (this->*next)();
            emit(hit->op, 0, 0, p);
        }
    }

    void equality() {
        static constexpr BinaryOp kOps[] = {{"==", Op::Eq}, {"!=", Op::Ne}};
        binaryLevel(kOps, &CodeGen::comparison);
    }

    void comparison() {
        static constexpr BinaryOp kOps[] = {
            {"<", Op::Lt}, {"<=", Op::Le}, {">", Op::Gt}, {">=", Op::Ge}};
        binaryLevel(kOps, &CodeGen::additive);
    }

    void additive() {
        static constexpr BinaryOp kOps[] = {{"+", Op::Add}, {"-", Op::Sub}};
        binaryLevel(kOps, &CodeGen::multiplicative);
    }

    void multiplicative() {
        static constexpr BinaryOp kOps[] = {{"*", Op::Mul}, {"/", Op::Div}, {"%", Op::Mod}};
        binaryLevel(kOps, &CodeGen::unary);
    }

    // unary := ('-' | '+' | '!') unary | power. Unary minus binds looser than '^' on its
    // left: -2^2 = -(2^2) = -4, as in mathematics and cpfg.
    void unary() {
        Nesting nest(*this);
        if (!nest.ok()) return;
        if (lex_.is("-")) {
            size_t p = lex_.next().pos;
            unary();
            emit(Op::Neg, 0, 0, p);
        } else if (lex_.is("+")) {
            lex_.next();
            unary();
        } else if (lex_.is("!")) {
            size_t p = lex_.next().pos;
            unary();
            emit(Op::Not, 0, 0, p);
        } else {
            power();
        }
    }

    // power := primary ('^' unary)? — right-associative, and its right operand may carry a
    // sign: 2^-1 = 0.5, 2^3^2 = 2^9.
    void power() {
        primary();
        if (lex_.is("^")) {
            size_t p = lex_.next().pos;
            unary();
            emit(Op::Pow, 0, 0, p);
        }
    }

    void primary() {
        const Token& t = lex_.peek();
        if (failed_) return;
        switch (t.kind) {
            case TokKind::Number: {
                Token n = lex_.next();
                if (n.outOfRange) {
                    error(n.pos, fmt::format("the number '{}' is too large (the largest is about "
                                             "1.8e308)",
                                             n.text));
                    return;
                }
                emitConst(n.number, n.pos);
                return;
            }
            case TokKind::Ident: {
                Token id = lex_.next();
                if (lex_.is("(")) {
                    call(id);
                } else {
                    load(id);
                }
                return;
            }
            case TokKind::Punct:
                if (t.text == "(") {
                    size_t open = lex_.next().pos;
                    expression();
                    if (!lex_.is(")")) {
                        error(open, "unmatched '('");
                        return;
                    }
                    lex_.next();
                    return;
                }
                if (t.text == ")") {
                    error(t.pos, "unmatched ')'");
                    return;
                }
                error(t.pos, fmt::format("expected a value, found '{}'", t.text));
                return;
            case TokKind::String:
                error(t.pos,
                      "string values are only allowed in printf-like calls, which "
                      "Sylva does not support yet");
                return;
            case TokKind::End:
                error(t.pos, "expected a value, found the end of the expression");
                return;
            case TokKind::Bad:
                error(t.pos, fmt::format("unexpected character '{}' in expression", t.text));
                return;
        }
    }

    void call(const Token& id) {
        size_t open = lex_.next().pos;
        int argc = 0;
        if (!lex_.is(")")) {
            for (;;) {
                expression();
                if (failed_) return;
                ++argc;
                if (lex_.is(",")) {
                    lex_.next();
                    continue;
                }
                break;
            }
        }
        if (!lex_.is(")")) {
            error(open, "unmatched '(' in function call");
            return;
        }
        lex_.next();
        const BuiltinInfo* b = findBuiltin(id.text);
        if (b == nullptr) {
            error(id.pos, fmt::format("unknown function '{}'", id.text));
            return;
        }
        if (argc < b->minArgs || argc > b->maxArgs) {
            std::string expect = b->minArgs == b->maxArgs
                                     ? std::to_string(b->minArgs)
                                     : fmt::format("{} or {}", b->minArgs, b->maxArgs);
            error(id.pos, fmt::format("function '{}' takes {} argument{}, given {}", id.text,
                                      expect, b->maxArgs == 1 ? "" : "s", argc));
            return;
        }
        if (b->random) scope_.usesRandom = true;
        emit(Op::Call, static_cast<int32_t>(b->id), static_cast<uint8_t>(argc), id.pos);
    }

    void load(const Token& id) {
        std::string name(id.text);
        auto f = std::find(scope_.frame.begin(), scope_.frame.end(), name);
        if (f != scope_.frame.end()) {
            emit(Op::Load, static_cast<int32_t>(f - scope_.frame.begin()), 0, id.pos);
            return;
        }
        if (scope_.globals != nullptr && scope_.kind != Scope::Kind::Constant) {
            auto g = std::find(scope_.globals->begin(), scope_.globals->end(), name);
            if (g != scope_.globals->end()) {
                emit(Op::LoadGlobal, static_cast<int32_t>(g - scope_.globals->begin()), 0, id.pos);
                return;
            }
        }
        if (findBuiltin(name) != nullptr) {
            error(id.pos, fmt::format("function '{}' used without arguments", name));
            return;
        }
        error(id.pos, fmt::format("undefined name '{}'", name));
    }

    // statements := statement* ; statement := name '=' expr ';' | if | while | do | expr ';'
    void statements(bool untilBrace) {
        while (!failed_) {
            if (lex_.peek().kind == TokKind::End) {
                if (untilBrace) error(lex_.peek().pos, "expected '}' to close the block");
                return;
            }
            if (lex_.is("}")) {
                if (!untilBrace) error(lex_.peek().pos, "unmatched '}'");
                return;
            }
            statement();
        }
    }

    void bracedBlock(const char* what) {
        if (!lex_.is("{")) {
            error(lex_.peek().pos,
                  fmt::format("expected '{{' after {} (braces are required)", what));
            return;
        }
        lex_.next();
        statements(true);
        if (failed_) return;
        lex_.next();  // '}'
    }

    void condition(const char* what) {
        if (!lex_.is("(")) {
            error(lex_.peek().pos, fmt::format("expected '(' after {}", what));
            return;
        }
        size_t open = lex_.next().pos;
        expression();
        if (!lex_.is(")")) {
            error(open, "unmatched '('");
            return;
        }
        lex_.next();
    }

    void statement() {
        Nesting nest(*this);
        if (!nest.ok()) return;
        const Token& t = lex_.peek();
        if (t.kind == TokKind::Punct && t.text == ";") {
            lex_.next();
            return;
        }
        if (t.kind == TokKind::Ident && t.text == "if") {
            lex_.next();
            condition("if");
            size_t jf = emit(Op::JumpIfFalse);
            bracedBlock("if");
            if (lex_.isIdent("else")) {
                lex_.next();
                size_t jend = emit(Op::Jump);
                patch(jf);
                if (lex_.isIdent("if")) {
                    statement();
                } else {
                    bracedBlock("else");
                }
                patch(jend);
            } else {
                patch(jf);
            }
            return;
        }
        if (t.kind == TokKind::Ident && t.text == "while") {
            lex_.next();
            auto top = static_cast<int32_t>(prog_.code.size());
            condition("while");
            size_t jf = emit(Op::JumpIfFalse);
            bracedBlock("while");
            emit(Op::Jump, top);
            patch(jf);
            return;
        }
        if (t.kind == TokKind::Ident && t.text == "do") {
            lex_.next();
            auto top = static_cast<int32_t>(prog_.code.size());
            bracedBlock("do");
            if (!lex_.isIdent("while")) {
                error(lex_.peek().pos, "expected 'while' after a do block");
                return;
            }
            lex_.next();
            condition("while");
            size_t jf = emit(Op::JumpIfFalse);
            emit(Op::Jump, top);
            patch(jf);
            if (lex_.is(";")) lex_.next();
            return;
        }
        if (t.kind == TokKind::Ident && lex_.peekSecond().kind == TokKind::Punct &&
            lex_.peekSecond().text == "=") {
            Token id = lex_.next();
            lex_.next();  // '='
            expression();
            if (failed_) return;
            store(id);
            expectSemicolon();
            return;
        }
        expression();
        if (failed_) return;
        emit(Op::Pop);
        expectSemicolon();
    }

    void expectSemicolon() {
        if (lex_.is(";")) {
            lex_.next();
            return;
        }
        error(lex_.peek().pos, "expected ';' after the statement");
    }

    void store(const Token& id) {
        std::string name(id.text);
        if (findBuiltin(name) != nullptr || name == "if" || name == "while" || name == "do" ||
            name == "else") {
            error(id.pos, fmt::format("cannot assign to '{}'", name));
            return;
        }
        auto f = std::find(scope_.frame.begin(), scope_.frame.end(), name);
        if (f != scope_.frame.end() && scope_.kind == Scope::Kind::Production) {
            emit(Op::Store, static_cast<int32_t>(f - scope_.frame.begin()), 0, id.pos);
            return;
        }
        if (scope_.globals != nullptr &&
            (scope_.kind == Scope::Kind::Production || scope_.kind == Scope::Kind::Control)) {
            auto g = std::find(scope_.globals->begin(), scope_.globals->end(), name);
            if (g != scope_.globals->end()) {
                scope_.assignsGlobals = true;
                emit(Op::StoreGlobal, static_cast<int32_t>(g - scope_.globals->begin()), 0, id.pos);
                return;
            }
            if (scope_.kind == Scope::Kind::Control) {
                scope_.globals->push_back(name);
                scope_.assignsGlobals = true;
                emit(Op::StoreGlobal, static_cast<int32_t>(scope_.globals->size() - 1), 0, id.pos);
                return;
            }
        }
        if (scope_.kind == Scope::Kind::Production) {
            scope_.frame.push_back(name);
            emit(Op::Store, static_cast<int32_t>(scope_.frame.size() - 1), 0, id.pos);
            return;
        }
        error(id.pos, fmt::format("cannot assign to '{}' here", name));
    }

  private:
    void push(int n) {
        depth_ += n;
        maxDepth_ = std::max<uint32_t>(maxDepth_, static_cast<uint32_t>(std::max(depth_, 0)));
    }

    Program& prog_;
    DiagnosticSink& sink_;
    Span span_;
    Scope& scope_;
    Lexer lex_;
    ConstantIndex& constants_;
    bool failed_ = false;
    int depth_ = 0;
    uint32_t maxDepth_ = 0;
    uint32_t nesting_ = 0;  // levels of recursion now open (see Nesting)
};

constexpr uint32_t kMaxStack = 250;

bool isConstantCode(const Program& p, size_t b, size_t e) {
    for (size_t i = b; i < e; ++i) {
        Op op = p.code[i].op;
        if (op == Op::Load || op == Op::LoadGlobal || op == Op::Store || op == Op::StoreGlobal)
            return false;
        if (op == Op::Call) {
            auto f = static_cast<Builtin>(p.code[i].arg);
            if (f == Builtin::Ran || f == Builtin::Nran || f == Builtin::Srand) return false;
        }
    }
    return true;
}

}  // namespace

ConstantIndex& Compiler::constants() {
    // Constants the program held before this compiler saw it are indexed first.
    for (size_t k = constants_.size(); k < program_.consts.size(); ++k) {
        uint64_t bits = 0;
        std::memcpy(&bits, &program_.consts[k], sizeof bits);
        constants_.emplace(bits, static_cast<uint32_t>(k));
    }
    return constants_;
}

Compiled Compiler::expression(Span span, Scope& scope) {
    Compiled out;
    size_t start = program_.code.size();
    CodeGen gen(program_, sink_, span, scope, constants());
    if (gen.lexer().peek().kind == TokKind::End) {
        gen.error(span.begin, "empty expression");
    } else {
        gen.expression();
        const Token& rest = gen.lexer().peek();
        if (!gen.failed() && rest.kind != TokKind::End) {
            if (rest.kind == TokKind::Punct && rest.text == ")")
                gen.error(rest.pos, "unmatched ')'");
            else
                gen.error(rest.pos, fmt::format("unexpected '{}' after the expression", rest.text));
        }
    }
    if (!gen.failed() && gen.maxDepth() > kMaxStack)
        gen.error(span.begin, "expression too deeply nested");
    if (gen.failed()) {
        program_.code.resize(start);
        program_.locs.resize(start);
        return out;
    }
    gen.emit(Op::Return);
    out.code.begin = static_cast<uint32_t>(start);
    out.code.maxStack = gen.maxDepth();
    if (isConstantCode(program_, start, program_.code.size())) {
        EvalEnv env;
        env.consts = program_.consts.data();
        out.value = execute(program_.code.data(), out.code, nullptr, env);
        out.constant = true;
        // Replace the code by the folded constant.
        program_.code.resize(start);
        program_.locs.resize(start);
        CodeGen fold(program_, sink_, span, scope, constants());
        fold.emitConst(out.value, span.begin);
        fold.emit(Op::Return);
        out.code.maxStack = 1;
    }
    return out;
}

CodeRef Compiler::block(Span span, Scope& scope) {
    size_t start = program_.code.size();
    CodeGen gen(program_, sink_, span, scope, constants());
    gen.statements(false);
    if (!gen.failed() && gen.maxDepth() > kMaxStack)
        gen.error(span.begin, "expression too deeply nested");
    if (gen.failed()) {
        program_.code.resize(start);
        program_.locs.resize(start);
        return {};
    }
    if (program_.code.size() == start) return {};  // an empty block does nothing
    gen.emit(Op::Return);
    CodeRef ref;
    ref.begin = static_cast<uint32_t>(start);
    ref.maxStack = gen.maxDepth();
    return ref;
}

bool Compiler::constant(Span span, double& value, const char* what) {
    Scope scope;
    scope.kind = Scope::Kind::Constant;
    size_t errorsBefore = sink_.diagnostics().size();
    Compiled c = expression(span, scope);
    if (!c.code.present()) return false;
    if (!c.constant) {
        if (sink_.diagnostics().size() == errorsBefore)
            sink_.error(span.loc(), fmt::format("{} must be a constant expression", what));
        return false;
    }
    value = c.value;
    return true;
}

std::vector<std::string> Compiler::assignedNames(std::string_view t) {
    std::vector<std::string> names;
    size_t i = 0;
    while (i < t.size()) {
        if (t[i] == '"') {
            size_t e = t.find('"', i + 1);
            i = e == std::string_view::npos ? t.size() : e + 1;
            continue;
        }
        if (isDigit(t[i])) {
            while (i < t.size() && (isIdentChar(t[i]) || t[i] == '.')) ++i;
            continue;
        }
        if (!isIdentStart(t[i])) {
            ++i;
            continue;
        }
        size_t b = i;
        while (i < t.size() && isIdentChar(t[i])) ++i;
        size_t j = i;
        while (j < t.size() && (t[j] == ' ' || t[j] == '\t' || t[j] == '\n')) ++j;
        if (j < t.size() && t[j] == '=' && (j + 1 >= t.size() || t[j + 1] != '=')) {
            std::string n(t.substr(b, i - b));
            if (std::find(names.begin(), names.end(), n) == names.end()) names.push_back(n);
        }
    }
    return names;
}

}  // namespace sylva::lsys
