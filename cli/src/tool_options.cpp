#include "exo/cli/tool_options.hpp"

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <iostream>
#include <sstream>
#include <stdexcept>
#include <system_error>
#include <utility>

namespace exo::cli {
namespace {

/// "OPTION: detail", or the detail alone for an empty option (a validator's message).
std::string Named(std::string_view option, const std::string& detail) {
  return option.empty() ? detail : std::string(option) + ": " + detail;
}

/// The help layout of ToolText: usage, description, arguments, options (-h, --help last),
/// footer.
class ToolFormatter final : public CLI::Formatter {
 public:
  explicit ToolFormatter(std::string synopsis) : synopsis_(std::move(synopsis)) {}

  std::string make_usage(const CLI::App* /*app*/, std::string /*name*/) const override {
    return "usage: " + synopsis_ + "\n";
  }
  std::string make_help(const CLI::App* app, std::string name,
                        CLI::AppFormatMode mode) const override {
    return make_usage(app, std::move(name)) + "\n" + make_description(app) + make_positionals(app) +
           make_groups(app, mode) + "\n" + make_footer(app);
  }
  std::string make_group(std::string group, bool is_positional,
                         std::vector<const CLI::Option*> opts) const override {
    std::stable_partition(opts.begin(), opts.end(),
                          [](const CLI::Option* opt) { return opt->get_name() != "--help"; });
    return CLI::Formatter::make_group(std::move(group), is_positional, std::move(opts));
  }
  // The value's name only: that an option is required or excludes another is in the synopsis
  // and the description, as it was in the hand-written help texts.
  std::string make_option_opts(const CLI::Option* opt) const override {
    const std::string type = opt->get_type_size() != 0 ? opt->get_type_name() : std::string();
    return type.empty() ? type : " " + type;
  }
  std::string make_option_name(const CLI::Option* opt, bool is_positional) const override {
    std::string names = CLI::Formatter::make_option_name(opt, is_positional);
    for (std::size_t at = names.find(','); at != std::string::npos; at = names.find(',', at + 2)) {
      names.insert(at + 1, " ");
    }
    return names;
  }

 private:
  std::string synopsis_;
};

/// The option `name` of `app` (nullptr when there is none).
const CLI::Option* FindOption(const CLI::App& app, std::string_view name) {
  for (const CLI::Option* opt : app.get_options()) {
    if (opt->get_name() == name) return opt;
  }
  return nullptr;
}

}  // namespace

std::vector<std::string> ParseInterfaceList(std::string_view text, std::string_view option) {
  std::vector<std::string> out;
  std::size_t start = 0;
  while (start <= text.size()) {
    const std::size_t comma = std::min(text.find(',', start), text.size());
    if (comma == start) {
      throw std::invalid_argument(
          Named(option, "empty interface name in '" + std::string(text) + "'"));
    }
    out.emplace_back(text.substr(start, comma - start));
    start = comma + 1;
  }
  return out;
}

std::vector<std::uint8_t> ParseNodeList(std::string_view text, std::string_view option) {
  std::vector<std::uint8_t> nodes;
  const auto fail = [&](std::string_view part) {
    throw std::invalid_argument(
        Named(option, "'" + std::string(part) + "' is not a node id 1..127 or a range like 5-9"));
  };
  const auto number = [&](std::string_view s) {
    if (s.empty() || s.size() > 3) fail(s);
    int v = 0;
    for (const char c : s) {
      if (c < '0' || c > '9') fail(s);
      v = v * 10 + (c - '0');
    }
    if (v < 1 || v > 127) fail(s);
    return static_cast<std::uint8_t>(v);
  };
  std::size_t start = 0;
  while (start <= text.size()) {
    const std::size_t comma = text.find(',', start);
    const std::string_view part = text.substr(
        start, comma == std::string_view::npos ? std::string_view::npos : comma - start);
    const std::size_t dash = part.find('-');
    const std::uint8_t lo = number(part.substr(0, dash));
    const std::uint8_t hi = dash == std::string_view::npos ? lo : number(part.substr(dash + 1));
    if (hi < lo) fail(part);
    for (unsigned n = lo; n <= hi; ++n) {
      const auto id = static_cast<std::uint8_t>(n);
      if (std::find(nodes.begin(), nodes.end(), id) != nodes.end()) {
        throw std::invalid_argument(Named(option, "node " + std::to_string(n) + " listed twice"));
      }
      nodes.push_back(id);
    }
    if (comma == std::string_view::npos) break;
    start = comma + 1;
  }
  return nodes;
}

std::int64_t ParseInteger(std::string_view text, std::string_view option, std::int64_t lo,
                          std::int64_t hi, int base) {
  const auto fail = [&] {
    std::ostringstream msg;
    msg << "'" << text << "' is not " << (base == 16 ? "a hex integer" : "an integer") << " in ";
    const auto put = [&](std::int64_t v) {
      if (base != 16) {
        msg << v;
      } else {
        const std::uint64_t magnitude =
            v < 0 ? 0 - static_cast<std::uint64_t>(v) : static_cast<std::uint64_t>(v);
        msg << (v < 0 ? "-" : "") << std::hex << std::uppercase << magnitude << std::dec;
      }
    };
    put(lo);
    msg << "..";
    put(hi);
    throw std::invalid_argument(Named(option, msg.str()));
  };
  std::string_view digits = text;
  const bool negative = !digits.empty() && digits.front() == '-';
  if (negative) digits.remove_prefix(1);
  int radix = base;
  if (base == 0) {
    radix = 10;
    if (digits.size() > 1 && digits[0] == '0' && (digits[1] == 'x' || digits[1] == 'X')) {
      radix = 16;
      digits.remove_prefix(2);
    } else if (digits.size() > 1 && digits[0] == '0') {
      radix = 8;
      digits.remove_prefix(1);
    }
  }
  // The magnitude as unsigned: from_chars takes no sign there, so "--5" or "0x-5" fail.
  std::uint64_t magnitude = 0;
  const auto [end, ec] =
      std::from_chars(digits.data(), digits.data() + digits.size(), magnitude, radix);
  if (digits.empty() || ec != std::errc() || end != digits.data() + digits.size()) fail();
  constexpr std::uint64_t kMaxPositive = INT64_MAX;
  if (magnitude > kMaxPositive + (negative ? 1 : 0)) fail();
  const std::int64_t v =
      negative ? static_cast<std::int64_t>(0 - magnitude) : static_cast<std::int64_t>(magnitude);
  if (v < lo || v > hi) fail();
  return v;
}

double ParseNumber(std::string_view text, std::string_view option, double lo, double hi) {
  double v = 0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
  if (text.empty() || ec != std::errc() || end != text.data() + text.size() || !std::isfinite(v) ||
      v < lo || v > hi) {
    std::ostringstream msg;
    msg << "'" << text << "' is not a number in " << lo << ".." << hi;
    throw std::invalid_argument(Named(option, msg.str()));
  }
  return v;
}

CLI::Validator Checked(std::function<void(const std::string&)> check) {
  return CLI::Validator(
      [fn = std::move(check)](std::string& text) -> std::string {
        try {
          fn(text);
        } catch (const std::exception& e) {
          return e.what();
        }
        return {};
      },
      std::string());
}

CLI::Validator InterfaceList() {
  return Checked([](const std::string& text) { (void)ParseInterfaceList(text, ""); });
}

CLI::Validator NodeList() {
  return Checked([](const std::string& text) { (void)ParseNodeList(text, ""); });
}

CLI::Validator IntegerIn(std::int64_t lo, std::int64_t hi, int base) {
  return CLI::Validator(
      [lo, hi, base](std::string& text) -> std::string {
        try {
          text = std::to_string(ParseInteger(text, "", lo, hi, base));
        } catch (const std::invalid_argument& e) {
          return e.what();
        }
        return {};
      },
      std::string());
}

CLI::Validator HexIn(std::int64_t lo, std::int64_t hi) { return IntegerIn(lo, hi, 16); }

CLI::Validator NumberIn(double lo, double hi) {
  return CLI::Validator(
      [lo, hi](std::string& text) -> std::string {
        try {
          const double v = ParseNumber(text, "", lo, hi);
          // Hex float: strtold (CLI11's conversion) reads it back exactly.
          std::array<char, 64> buf{};
          const double magnitude = std::fabs(v);
          const auto res =
              std::to_chars(buf.data(), buf.data() + buf.size(), magnitude, std::chars_format::hex);
          text = std::string(std::signbit(v) ? "-0x" : "0x") + std::string(buf.data(), res.ptr);
        } catch (const std::invalid_argument& e) {
          return e.what();
        }
        return {};
      },
      std::string());
}

CLI::Validator OneOf(std::vector<std::string> choices) {
  return Checked([all = std::move(choices)](const std::string& text) {
    if (std::find(all.begin(), all.end(), text) != all.end()) return;
    std::string expected;
    for (std::size_t i = 0; i < all.size(); ++i) {
      expected += std::string(i == 0 ? "" : i + 1 == all.size() ? " or " : ", ") + all[i];
    }
    throw std::invalid_argument("expected " + expected + ", got '" + text + "'");
  });
}

CLI::Option* AddInterfaceList(CLI::App& app, const std::string& name, std::vector<std::string>& out,
                              const std::string& description) {
  return app
      .add_option_function<std::string>(
          name, [&out, name](const std::string& text) { out = ParseInterfaceList(text, name); },
          description)
      ->type_name("LIST")
      ->check(InterfaceList());
}

CLI::Option* AddNodeList(CLI::App& app, const std::string& name, std::vector<std::uint8_t>& out,
                         const std::string& description) {
  return app
      .add_option_function<std::string>(
          name, [&out, name](const std::string& text) { out = ParseNodeList(text, name); },
          description)
      ->type_name("LIST")
      ->check(NodeList());
}

CLI::Option* Repeatable(CLI::Option* option) {
  return option->expected(1)->allow_extra_args(false)->multi_option_policy(
      CLI::MultiOptionPolicy::TakeAll);
}

std::unique_ptr<CLI::App> MakeApp(const ToolText& text) {
  auto app = std::make_unique<CLI::App>(std::string(text.description), std::string(text.name));
  auto formatter = std::make_shared<ToolFormatter>(std::string(text.synopsis));
  formatter->column_width(text.column);
  formatter->label("Positionals", "arguments");
  app->formatter(formatter);
  app->footer(std::string(text.footer));
  app->option_defaults()->group("options")->multi_option_policy(CLI::MultiOptionPolicy::TakeLast);
  app->set_help_flag("-h,--help", "this text");
  return app;
}

std::string UsageMessage(const CLI::App& app, const CLI::Error& error) {
  std::string what = error.what();
  if (dynamic_cast<const CLI::RequiredError*>(&error) != nullptr) {
    for (const CLI::Option* opt : app.get_options()) {
      if (opt->get_required() && opt->count() == 0) {
        const std::string type = opt->get_type_name();
        return opt->get_name() + (type.empty() ? "" : " " + type) + " is required";
      }
    }
  } else if (dynamic_cast<const CLI::ExtrasError*>(&error) != nullptr) {
    const std::vector<std::string> extra = app.remaining(false);
    if (!extra.empty()) {
      const std::string& a = extra.front();
      return (a.size() > 1 && a[0] == '-' ? "unknown option '" : "unexpected argument '") + a + "'";
    }
  } else if (dynamic_cast<const CLI::ArgumentMismatch*>(&error) != nullptr) {
    // CLI11: "--hold: 1 required S missing".
    const std::size_t colon = what.find(": ");
    if (colon != std::string::npos && what.ends_with(" missing") &&
        FindOption(app, std::string_view(what).substr(0, colon)) != nullptr) {
      return what.substr(0, colon) + " needs a value";
    }
  }
  return what;
}

std::optional<int> Parse(CLI::App& app, int argc, const char* const* argv, int usage_status) {
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp&) {
    std::cout << app.help();
    return 0;
  } catch (const CLI::ParseError& e) {
    const auto formatter = std::dynamic_pointer_cast<CLI::Formatter>(app.get_formatter());
    std::cerr << app.get_name() << ": " << UsageMessage(app, e) << '\n'
              << (formatter ? formatter->make_usage(&app, app.get_name()) : std::string())
              << app.get_name() << " --help lists every option and the exit statuses\n";
    return usage_status;
  }
  return std::nullopt;
}

}  // namespace exo::cli
