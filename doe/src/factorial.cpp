// Two-level full and fractional factorials, general multi-level factorials and the alias
// structure of a fractional factorial (Box, Hunter & Hunter 2005, ch. 5–6; Montgomery, Design and
// Analysis of Experiments, ch. 8).
#include "detail.hpp"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <bit>
#include <cctype>
#include <cstdint>

namespace doe {

namespace {

constexpr int max_two_level_factors = 20;  // 2^20 runs: far beyond any lab campaign
constexpr int max_letter_factors = 26;     // effects are written with letters A..Z

// A product of factors ("word"): bit i set = factor i appears; sign for generators like D = -ABC.
struct Word {
    std::uint32_t mask = 0;
    int sign = 1;
};

Word multiply(Word a, Word b) { return {a.mask ^ b.mask, a.sign * b.sign}; }  // since X_i^2 = I

std::string letters(std::uint32_t mask) {
    std::string out;
    for (int i = 0; i < max_letter_factors; ++i)
        if (mask & (1u << i)) out += static_cast<char>('A' + i);
    return out;
}

// The empty word is the identity I (an effect aliased with the mean in a resolution II design).
std::string word_text(Word w) {
    std::string text = w.sign < 0 ? "-" : "";
    text.append(w.mask ? letters(w.mask) : "I");
    return text;
}

// Shorter words first, then alphabetical: "I = ABD = ACE = BCDE".
bool word_order(Word a, Word b) {
    const int la = std::popcount(a.mask), lb = std::popcount(b.mask);
    return la != lb ? la < lb : letters(a.mask) < letters(b.mask);
}

std::string roman(int n) {
    static const char* numerals[] = {"", "I", "II", "III", "IV", "V", "VI", "VII", "VIII", "IX", "X"};
    return n >= 1 && n <= 10 ? numerals[n] : std::to_string(n);
}

std::string trimmed(const std::string& s) {
    std::string out;
    for (char c : s)
        if (!std::isspace(static_cast<unsigned char>(c))) out += c;
    return out;
}

struct Generator {
    int added = 0;  ///< factor the generator defines
    Word product;   ///< signed product of base factors
};

class GeneratorParser {
public:
    GeneratorParser(int n_factors, int n_generators, const std::vector<std::string>& names)
        : n_factors_(n_factors), n_base_(n_factors - n_generators), names_(names) {}

    Generator parse(const std::string& text) const {
        const std::string compact = trimmed(text);
        const auto eq = compact.find('=');
        if (eq == std::string::npos || compact.find('=', eq + 1) != std::string::npos)
            throw InputError(fmt::format("generator '{}' must have the form D=ABC or X4=X1*X2*X3", text));
        const Word lhs = product(compact.substr(0, eq), text);
        const Word rhs = product(compact.substr(eq + 1), text);
        if (std::popcount(lhs.mask) != 1 || lhs.sign < 0)
            throw InputError(fmt::format("generator '{}': the left side must be one factor", text));
        const int added = std::countr_zero(lhs.mask);
        if (added < n_base_)
            throw InputError(fmt::format("generator '{}' defines base factor {}; generators define factors {}..{}",
                                         text, names_[added], names_[n_base_], names_.back()));
        if (rhs.mask >> n_base_)
            throw InputError(fmt::format("generator '{}': the right side may use only the base factors {}..{}", text,
                                         names_.front(), names_[n_base_ - 1]));
        return {added, rhs};
    }

private:
    // "ABC", "X1*X2*X3", "-AB": each piece is a factor name or a run of letters A.. .
    Word product(const std::string& term, const std::string& text) const {
        Word w;
        std::string rest = term;
        if (!rest.empty() && (rest[0] == '-' || rest[0] == '+')) {
            w.sign = rest[0] == '-' ? -1 : 1;
            rest.erase(0, 1);
        }
        if (rest.empty()) throw InputError(fmt::format("generator '{}' has an empty side", text));
        std::size_t start = 0;
        while (start <= rest.size()) {
            const std::size_t star = std::min(rest.find('*', start), rest.size());
            for (int f : factors_of(rest.substr(start, star - start), text)) {
                if (w.mask & (1u << f))
                    throw InputError(fmt::format("generator '{}' uses factor {} twice", text, names_[f]));
                w.mask |= 1u << f;
            }
            start = star + 1;
        }
        return w;
    }

    std::vector<int> factors_of(const std::string& piece, const std::string& text) const {
        for (int i = 0; i < n_factors_; ++i)
            if (names_[i] == piece) return {i};
        std::vector<int> out;
        for (char c : piece) {
            const int f = c - 'A';
            if (f < 0 || f >= n_factors_)
                throw InputError(fmt::format("generator '{}': unknown factor '{}'{} (use letters A..{} or the names {}..{})", text,
                                             std::string(1, c), piece.size() > 1 ? fmt::format(" in '{}'", piece) : std::string(),
                                             static_cast<char>('A' + n_factors_ - 1), names_.front(), names_.back()));
            out.push_back(f);
        }
        if (out.empty()) throw InputError(fmt::format("generator '{}' has an empty factor between '*'", text));
        return out;
    }

    int n_factors_;
    int n_base_;
    const std::vector<std::string>& names_;
};

// Checks sizes and parses the generators, one per added factor k-p+1..k, each defined once.
std::vector<Generator> parse_generators(int n_factors, const std::vector<std::string>& generators,
                                        const std::vector<std::string>& names, const char* builder) {
    const int p = static_cast<int>(generators.size());
    if (n_factors < 2 || n_factors > max_letter_factors)
        throw InputError(fmt::format("{}: n_factors must be 2..{} (got {})", builder, max_letter_factors, n_factors));
    if (p >= n_factors)
        throw InputError(fmt::format("{}: {} generators leave no base factors for {} factors", builder, p, n_factors));
    if (n_factors - p > max_two_level_factors)
        throw InputError(fmt::format("{}: 2^{} runs is too many", builder, n_factors - p));
    const GeneratorParser parser(n_factors, p, names);
    std::vector<Generator> parsed;
    for (const auto& text : generators) {
        const Generator g = parser.parse(text);
        for (const auto& earlier : parsed)
            if (earlier.added == g.added)
                throw InputError(fmt::format("{}: factor {} has two generators", builder, names[g.added]));
        parsed.push_back(g);
    }
    return parsed;
}

// All 2^p - 1 products of the generator words X_added * product = I (Montgomery §8.2).
std::vector<Word> defining_words(const std::vector<Generator>& generators) {
    std::vector<Word> words;
    const std::uint32_t subsets = 1u << generators.size();
    for (std::uint32_t s = 1; s < subsets; ++s) {
        Word w;
        for (std::size_t g = 0; g < generators.size(); ++g)
            if (s & (1u << g)) w = multiply(w, multiply({1u << generators[g].added, 1}, generators[g].product));
        words.push_back(w);
    }
    std::sort(words.begin(), words.end(), word_order);
    return words;
}

std::vector<std::uint32_t> effects_up_to_two_factor(int n_factors) {
    std::vector<std::uint32_t> effects;
    for (int i = 0; i < n_factors; ++i) effects.push_back(1u << i);
    for (int i = 0; i < n_factors; ++i)
        for (int j = i + 1; j < n_factors; ++j) effects.push_back((1u << i) | (1u << j));
    return effects;
}

AliasStructure aliases_of(int n_factors, const std::vector<Generator>& generators) {
    AliasStructure out;
    if (generators.empty()) return out;
    const std::vector<Word> words = defining_words(generators);
    out.resolution = std::popcount(words.front().mask);  // length of the shortest word
    for (Word w : words) out.defining_relation.push_back("I = " + word_text(w));

    // Alias chain of effect E: E = E*W for every defining word W; a chain is listed once, under
    // its first main effect or two-factor interaction.
    std::vector<std::uint32_t> listed;
    for (std::uint32_t effect : effects_up_to_two_factor(n_factors)) {
        if (std::find(listed.begin(), listed.end(), effect) != listed.end()) continue;
        std::vector<Word> chain;
        for (Word w : words) chain.push_back(multiply({effect, 1}, w));
        std::sort(chain.begin(), chain.end(), word_order);
        std::string line = letters(effect);
        for (Word a : chain) {
            line += " = " + word_text(a);
            listed.push_back(a.mask);
        }
        out.aliases.push_back(line);
    }
    return out;
}

void check_two_level_count(int n_factors, const char* builder) {
    if (n_factors < 1 || n_factors > max_two_level_factors)
        throw InputError(fmt::format("{}: n_factors must be 1..{} (got {})", builder, max_two_level_factors, n_factors));
}

}  // namespace

Design full_factorial(int n_factors, std::vector<std::string> names) {
    check_two_level_count(n_factors, "full_factorial");
    names = detail::names_or_default(std::move(names), n_factors, "full_factorial");
    return detail::make_design("full_factorial", detail::yates_matrix(n_factors), std::move(names));
}

Design general_factorial(const std::vector<int>& levels_per_factor, std::vector<std::string> names) {
    constexpr Eigen::Index max_runs = 1'000'000;
    if (levels_per_factor.empty()) throw InputError("general_factorial: no factors given");
    Eigen::Index runs = 1;
    for (std::size_t j = 0; j < levels_per_factor.size(); ++j) {
        if (levels_per_factor[j] < 2)
            throw InputError(fmt::format("general_factorial: factor {} needs at least 2 levels (got {})", j + 1,
                                         levels_per_factor[j]));
        runs *= levels_per_factor[j];
        if (runs > max_runs) throw InputError(fmt::format("general_factorial: more than {} runs", max_runs));
    }
    const int k = static_cast<int>(levels_per_factor.size());
    names = detail::names_or_default(std::move(names), k, "general_factorial");

    // Mixed-radix counting, first factor fastest (as Yates order); level l of L is -1 + 2l/(L-1).
    Eigen::MatrixXd coded(runs, k);
    for (Eigen::Index r = 0; r < runs; ++r) {
        Eigen::Index rest = r;
        for (int j = 0; j < k; ++j) {
            const int n_levels = levels_per_factor[static_cast<std::size_t>(j)];
            coded(r, j) = -1.0 + 2.0 * static_cast<double>(rest % n_levels) / (n_levels - 1);
            rest /= n_levels;
        }
    }
    return detail::make_design("general_factorial", std::move(coded), std::move(names));
}

AliasStructure alias_structure(int n_factors, const std::vector<std::string>& generators,
                               const std::vector<std::string>& names) {
    const auto resolved = detail::names_or_default(names, std::max(n_factors, 0), "alias_structure");
    return aliases_of(n_factors, parse_generators(n_factors, generators, resolved, "alias_structure"));
}

Design fractional_factorial(int n_factors, const std::vector<std::string>& generators, std::vector<std::string> names) {
    names = detail::names_or_default(std::move(names), std::max(n_factors, 0), "fractional_factorial");
    const std::vector<Generator> parsed = parse_generators(n_factors, generators, names, "fractional_factorial");
    const int n_base = n_factors - static_cast<int>(parsed.size());

    Eigen::MatrixXd coded(Eigen::Index{1} << n_base, n_factors);
    coded.leftCols(n_base) = detail::yates_matrix(n_base);
    for (const Generator& g : parsed) {
        coded.col(g.added).setConstant(g.product.sign);
        for (int f = 0; f < n_base; ++f)
            if (g.product.mask & (1u << f)) coded.col(g.added).array() *= coded.col(f).array();
    }

    const AliasStructure alias = aliases_of(n_factors, parsed);
    Design d = detail::make_design("fractional_factorial", std::move(coded), names);
    std::string mapping;
    for (int i = 0; i < n_factors; ++i) mapping += fmt::format("{}{}={}", i ? ", " : "", static_cast<char>('A' + i), names[i]);
    d.notes.push_back(fmt::format("2^({}-{}) fractional factorial, generators: {}", n_factors, parsed.size(),
                                  fmt::join(generators, ", ")));
    d.notes.push_back("letters: " + mapping);
    if (!parsed.empty()) {
        std::string relation = "defining relation: I";
        for (const auto& w : alias.defining_relation) relation += w.substr(1);  // "I = ABCD" -> " = ABCD"
        d.notes.push_back(relation);
        d.notes.push_back("resolution " + roman(alias.resolution));
    }
    for (const auto& line : alias.aliases) d.notes.push_back("alias: " + line);
    return d;
}

}  // namespace doe
