#pragma once
// The files the editor serves, embedded in the binary at build time (web/ and three.js from
// web/node_modules; cmake/probedeform_editor.cmake): no request reaches the file system.
#include <optional>
#include <string_view>

namespace probedeform::edit {

// The bytes of embedded file `name` ("index.html", "three.module.js", ...), if there is one.
std::optional<std::string_view> embedded_file(std::string_view name);

// The Content-Type of a served name, by its extension.
std::string_view content_type(std::string_view name);

}  // namespace probedeform::edit
