#pragma once
// graph.json (schema in docs/formats.md) and graph.dot.
#include <filesystem>
#include <string>

#include "tasc/graph/graph.hpp"

namespace tasc {

// Reads and validates graph.json; InputError(file, JSON pointer, problem) on any defect.
InteractionGraph read_graph_json(const std::filesystem::path& path);
InteractionGraph graph_from_json_text(const std::string& text, const std::string& source);
// The JSON text (2-space indent, keys in schema order, shortest round-trip numbers), including
// the derived candidate sets for people to read (ignored when reading).
std::string graph_to_json_text(const InteractionGraph& graph);
void write_graph_json(const InteractionGraph& graph, const std::filesystem::path& path);
// Graphviz: nodes labelled with their names, edges with the verb and constraints.
std::string graph_to_dot(const InteractionGraph& graph);
void write_graph_dot(const InteractionGraph& graph, const std::filesystem::path& path);

}  // namespace tasc
