// thead convert IN OUT: between every label format.
#include <cstdio>

#include "Commands.h"
#include "thead/base/Error.h"
#include "thead/labels/LabelFormat.h"
#include "thead/phonetics/PhoneSet.h"
#include "thead/phonetics/Syllabifier.h"

namespace thead::app {
namespace {

struct ConvertArgs {
  std::string in, out, from, to, tier, encoding = "utf8", phones;
  std::vector<std::string> with;
  bool syllabify = false;
  double sampleRate = 16000.0;
};

std::string formatList() {
  std::string s;
  for (auto n : core::allFormatNames()) s += (s.empty() ? "" : ", ") + std::string(n);
  return s;
}

core::LabelFormat parseFormat(const std::string& name) {
  auto f = core::formatFromName(name);
  if (!f) throw core::DataError("unknown label format \"" + name + "\" (formats: " + formatList() + ")");
  return *f;
}

core::TextEncoding parseEncoding(const std::string& name) {
  if (name == "utf8" || name == "utf-8") return core::TextEncoding::Utf8;
  if (name == "utf8-bom") return core::TextEncoding::Utf8WithBom;
  if (name == "utf16" || name == "utf-16" || name == "utf16be") return core::TextEncoding::Utf16BE;
  if (name == "utf16le") return core::TextEncoding::Utf16LE;
  throw core::DataError("unknown encoding \"" + name + "\" (utf8, utf8-bom, utf16, utf16le)");
}

int runConvert(const ConvertArgs& a) {
  core::LabelReadOptions ro;
  ro.timitSampleRate = a.sampleRate;
  if (!a.from.empty()) ro.format = parseFormat(a.from);
  core::LabelTimeline tl = core::readLabels(a.in, ro);

  for (const auto& extra : a.with) {
    core::LabelReadOptions wo;
    wo.timitSampleRate = a.sampleRate;
    core::LabelTimeline more = core::readLabels(extra, wo);
    for (auto& tier : more.tiers) {
      std::string base = tier.name;
      for (int k = 2; tl.findTier(tier.name); ++k) tier.name = base + "-" + std::to_string(k);
      tl.tiers.push_back(std::move(tier));
    }
    tl.extent.begin = std::min(tl.extent.begin, more.extent.begin);
    tl.extent.end = std::max(tl.extent.end, more.extent.end);
  }

  if (!a.phones.empty()) {
    core::Tier* phones = const_cast<core::Tier*>(tl.phones());
    if (!phones) throw core::DataError("--phones: the input has no phone tier", core::ErrorContext::inFile(a.in));
    core::PhoneSet set;
    if (a.phones == "auto") {
      set = core::guessPhoneSet(*phones);
    } else {
      auto s = core::phoneSetFromName(a.phones);
      if (!s) throw core::DataError("unknown phone set \"" + a.phones + "\" (thesis, cmu, flite, timit, auto)");
      set = *s;
    }
    core::ThesisPhoneTier mapped = core::toThesisPhones(*phones, set);
    if (!mapped.unknownLabels.empty()) {
      std::string list;
      for (const auto& l : mapped.unknownLabels) list += (list.empty() ? "" : " ") + l;
      std::fprintf(stderr, "thead: warning: %s: labels not in the %s phone set, kept as they were: %s\n", a.in.c_str(),
                   std::string(core::phoneSetName(set)).c_str(), list.c_str());
    }
    *phones = std::move(mapped.tier);
  }

  core::LabelWriteOptions wo;
  wo.timitSampleRate = a.sampleRate;
  wo.tier = a.tier;
  wo.encoding = parseEncoding(a.encoding);
  if (!a.to.empty()) wo.format = parseFormat(a.to);
  auto outFormat = wo.format ? wo.format : core::formatForExtension(a.out);

  bool wantSyllables = a.syllabify || (outFormat == core::LabelFormat::Thesis);
  if (wantSyllables && !tl.syllables() && tl.phones() && tl.words()) {
    core::PhoneSet set = core::guessPhoneSet(*tl.phones());
    tl.tiers.push_back(core::syllabifyTier(*tl.phones(), *tl.words(), set));
  }
  core::writeLabels(tl, a.out, wo);
  return 0;
}

}  // namespace

void addConvertCommand(CLI::App& app, CommandRun& run) {
  auto args = std::make_shared<ConvertArgs>();
  CLI::App* c = app.add_subcommand("convert", "Convert a label file between formats (" + formatList() + ")");
  c->add_option("IN", args->in, "input label file (format detected from content and extension)")->required();
  c->add_option("OUT", args->out, "output label file (format from extension: .TextGrid .phn .align .wrd .txt)")
      ->required();
  c->add_option("--from", args->from, "input format: " + formatList());
  c->add_option("--to", args->to, "output format: " + formatList());
  c->add_option("--tier", args->tier, "tier to write to a single-tier format (default: words or phones)");
  c->add_option("--encoding", args->encoding, "TextGrid encoding: utf8 (default), utf8-bom, utf16, utf16le");
  c->add_option("--with", args->with, "add the tiers of another label file (e.g. a TIMIT .wrd beside its .phn)")
      ->expected(1)
      ->allow_extra_args(false)
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);  // one value a use: repeat the option
  c->add_option("--phones", args->phones,
                "map the phone tier to the thesis alphabet from: thesis, cmu, flite, timit, auto");
  c->add_flag("--syllabify", args->syllabify,
              "add a syllable tier from phones and words (always done when writing the thesis format)");
  c->add_option("--sample-rate", args->sampleRate, "sample rate of TIMIT sample units, Hz (default 16000)")
      ->check(CLI::PositiveNumber);
  c->callback([args, &run] { run = [args] { return runConvert(*args); }; });
}

}  // namespace thead::app
