// graph.json (graph_from_json_text, lib/tasc/graph/graph_io); a parsed graph must also re-write.
#include "fuzz_support.hpp"
#include "tasc/graph/graph_io.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  tasc::fuzz::expect_clean([&] {
    const tasc::InteractionGraph g =
        tasc::graph_from_json_text(tasc::fuzz::as_text(data, size), "fuzz.json");
    (void)tasc::graph_to_json_text(g);
    (void)tasc::graph_to_dot(g);
  });
  return 0;
}
