#include "apps/psp/height_option.h"

#include "core/text_reader.h"

namespace psp::apps {

void add_height_option(CLI::App& cmd, HeightOption& h, const std::string& help) {
  cmd.add_option_function<std::string>(
         "--height",
         [&h](const std::string& v) {
           h = {};
           if (v == "auto") {
             h.automatic = true;
             return;
           }
           double cm = 0;
           if (!parse_double(v, cm) || cm < 50 || cm > 250)
             throw CLI::ValidationError("--height",
                                        "a stature in cm (50 - 250) or auto, got '" + v + "'");
           h.cm = cm;
         },
         help)
      ->type_name("CM|auto");
}

}  // namespace psp::apps
