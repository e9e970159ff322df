// probedeform.Rig, Probe and Rig.probes: a rig as the C++ parser reads it (src/rig), shown and
// edited as Python objects. The rig's dict is written from the parsed rig; every edit changes
// that dict and reads it back through the parser, so that a rig built in a script is checked
// as a file is, with the same messages, and there is one reader of rigs.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cmath>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "api/handles.hpp"
#include "bindings.hpp"
#include "rig/attribute_type.hpp"
#include "rig/rig.hpp"
#include "util/error.hpp"

namespace py = pybind11;

namespace probedeform::python {

namespace {

// Equal bit for bit to the default (a -0 is written, as it was read).
bool same_bits(double a, double b) { return a == b && std::signbit(a) == std::signbit(b); }
bool same_bits(const Vec3& a, const Vec3& b) {
  return same_bits(a.x(), b.x()) && same_bits(a.y(), b.y()) && same_bits(a.z(), b.z());
}

py::list list_of(const Vec3& v) {
  py::list out;
  for (int i = 0; i < 3; ++i) out.append(v[i]);
  return out;
}

py::list row_major(const Mat4& m) {
  py::list out;
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) out.append(m(r, c));
  }
  return out;
}

py::dict pose_dict(const PoseSpec& pose) {
  py::dict d;
  if (pose.matrix) {
    d["matrix"] = row_major(*pose.matrix);
    return d;
  }
  if (!same_bits(pose.scale, Vec3::Ones())) d["scale"] = list_of(pose.scale);
  if (pose.rotate) {
    py::dict rotate;
    rotate["axis"] = list_of(pose.rotate->axis);
    rotate["degrees"] = pose.rotate->degrees;
    d["rotate"] = rotate;
  }
  if (!same_bits(pose.translate, Vec3::Zero())) d["translate"] = list_of(pose.translate);
  return d;
}

py::dict probe_dict(const ProbeSpec& probe) {
  py::dict d;
  d["name"] = probe.name;
  d["radius"] = probe.radius;
  d["strength"] = probe.strength;
  // Left out where it is the default, so that it follows a later change of radius.
  if (!same_bits(probe.constraint_radius, probe.radius / 2)) d["constraint_radius"] = probe.constraint_radius;
  py::dict rest;
  rest["matrix"] = row_major(probe.rest);
  d["rest"] = rest;
  if (probe.keys.empty()) {
    d["pose"] = pose_dict(probe.pose);
  } else {
    py::list keys;
    for (const Key& key : probe.keys) {
      py::dict k;
      k["frame"] = key.frame;
      k["pose"] = pose_dict(key.pose);
      keys.append(k);
    }
    d["keys"] = keys;
  }
  return d;
}

py::dict weight_settings_dict(const WeightSettings& settings) {
  py::dict d;
  d["mode"] = std::string(falloff_name(settings.falloff));
  d["power"] = settings.power;
  d["normalise"] = std::string(normalisation_name(settings.normalisation));
  if (!(settings.curve == WeightSettings{}.curve)) {
    py::list curve;
    for (const auto& [u, f] : settings.curve) curve.append(py::make_tuple(u, f));
    d["curve"] = curve;
  }
  return d;
}

// The rig's dict (rig.md), every value as parsed: what Rig.from_dict reads back to the same rig.
py::dict rig_dict(const Rig& rig) {
  py::dict d;
  d["version"] = rig.version;
  d["blend"] = std::string(blend_mode_name(rig.blend));
  py::dict weights = weight_settings_dict(rig.weights.rotation);
  if (!(rig.weights.stretch == rig.weights.rotation)) weights["stretch"] = weight_settings_dict(rig.weights.stretch);
  if (!(rig.weights.translation == rig.weights.rotation)) {
    weights["translation"] = weight_settings_dict(rig.weights.translation);
  }
  if (rig.weights.mask) weights["mask"] = *rig.weights.mask;
  d["weights"] = weights;
  d["envelope"] = rig.weights.envelope;
  d["fps"] = rig.fps;
  if (!rig.attributes.empty()) {
    py::dict attributes;
    for (const RigAttribute& a : rig.attributes) attributes[py::str(a.name)] = std::string(attribute_type_name(a.type));
    d["attributes"] = attributes;
  }
  py::list probes;
  for (const ProbeSpec& probe : rig.probes) probes.append(probe_dict(probe));
  d["probes"] = probes;
  return d;
}

// `d` read by the parser, messages naming `source`.
// NumPy values (arrays, scalars) are written as their lists and numbers.
Rig parse_dict(const py::dict& d, const std::string& source) {
  const py::cpp_function plain([source](const py::object& value) -> py::object {
    if (py::hasattr(value, "tolist")) return value.attr("tolist")();
    throw InputError(source + ": a value of type " + std::string(py::str(py::type::of(value).attr("__name__"))) +
                     " (expected numbers, strings, lists and dicts)");
  });
  std::string text;
  try {
    text =
        py::str(py::module_::import("json").attr("dumps")(d, py::arg("allow_nan") = false, py::arg("default") = plain));
  } catch (py::error_already_set& error) {
    if (!error.matches(PyExc_ValueError)) throw;
    throw InputError(source + ": a number is NaN or infinite (a rig's numbers are finite)");
  }
  return parse_rig(text, source);
}

api::Rig rig_of(Rig rig, std::string path) {
  return api::Rig(std::make_shared<const api::Rig::Impl>(api::Rig::Impl{std::move(rig), std::move(path)}));
}

// A 4x4 frame given as an array (row-major, as the rig's "matrix") or as the rig's dict.
py::object frame_value(const py::object& value, const std::string& what) {
  if (py::isinstance<py::dict>(value)) return value;
  const auto m = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(value);
  if (!m || m.ndim() != 2 || m.shape(0) != 4 || m.shape(1) != 4) {
    throw InputError(what + ": expected a (4, 4) matrix or a dict as rig.md has it");
  }
  py::dict d;
  d["matrix"] = py::array(m).attr("ravel")().attr("tolist")();
  return d;
}

std::size_t index_of(const Rig& rig, const std::string& name) {
  for (std::size_t i = 0; i < rig.probes.size(); ++i) {
    if (rig.probes[i].name == name) return i;
  }
  throw InputError("probe '" + name + "': not in the rig");
}

// A probe of a rig (editing it edits the rig), or one of its own, not yet in a rig.
class Probe {
 public:
  explicit Probe(const py::dict& d) { own_ = check_alone(d); }
  Probe(py::object rig, std::string name) : rig_(std::move(rig)), name_(std::move(name)) {}

  ProbeSpec spec() const {
    if (!rig_) return *own_;
    const Rig& rig = owner().impl().rig;
    return rig.probes[index_of(rig, name_)];
  }
  py::dict to_dict() const { return probe_dict(spec()); }

  // The probe's dict changed by `edit`, read back with its rig (or alone).
  template <typename Edit>
  void edit(Edit&& change) {
    py::dict d = to_dict();
    change(d);
    if (!rig_) {
      own_ = check_alone(d);
      return;
    }
    api::Rig& rig = owner();
    py::dict whole = rig_dict(rig.impl().rig);
    py::list probes = whole["probes"];
    probes[index_of(rig.impl().rig, name_)] = d;
    rig = rig_of(parse_dict(whole, rig.path()), rig.path());
    name_ = py::str(d["name"]);
  }

  bool attached() const { return rig_.has_value(); }
  const std::string& name() const { return rig_ ? name_ : own_->name; }

 private:
  api::Rig& owner() const { return rig_->cast<api::Rig&>(); }

  static ProbeSpec check_alone(const py::dict& d) {
    py::dict rig;
    py::list probes;
    probes.append(d);
    rig["probes"] = probes;
    return parse_dict(rig, "probe").probes[0];
  }

  std::optional<py::object> rig_;  // the Python Rig, kept alive by the probe
  std::string name_;               // in the rig
  std::optional<ProbeSpec> own_;   // without a rig
};

// A key's frame as the rig holds it, or a new one.
py::list keys_with(const py::dict& probe, double frame, const py::object& pose) {
  py::list keys;
  bool placed = false;
  if (probe.contains("keys")) {
    for (const py::handle key : probe["keys"].cast<py::list>()) {
      const double at = key["frame"].cast<double>();
      if (at == frame) {
        placed = true;
        if (pose.is_none()) continue;
        py::dict changed;
        changed["frame"] = frame;
        changed["pose"] = frame_value(pose, "pose");
        keys.append(changed);
      } else {
        keys.append(key);
      }
    }
  }
  if (!placed && !pose.is_none()) {
    py::dict added;
    added["frame"] = frame;
    added["pose"] = frame_value(pose, "pose");
    keys.append(added);
  }
  if (!placed && pose.is_none()) {
    throw InputError("probe '" + std::string(py::str(probe["name"])) + "': no key at frame " +
                     std::string(py::str(py::float_(frame))));
  }
  return keys;
}

py::array matrix_array(const Mat4& m) {
  py::array_t<double> out({py::ssize_t(4), py::ssize_t(4)});
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) out.mutable_at(r, c) = m(r, c);
  }
  return std::move(out);
}

// Rig.probes: the rig's probes in file order, by index or name; append and remove edit it.
class ProbeList {
 public:
  explicit ProbeList(py::object rig) : rig_(std::move(rig)) {}

  std::size_t size() const { return rig().probes.size(); }
  Probe at(const py::object& key) const { return Probe(rig_, name_at(key)); }
  std::vector<std::string> names() const {
    std::vector<std::string> out;
    for (const ProbeSpec& p : rig().probes) out.push_back(p.name);
    return out;
  }
  bool contains(const std::string& name) const {
    for (const ProbeSpec& p : rig().probes) {
      if (p.name == name) return true;
    }
    return false;
  }

  Probe append(const py::object& probe) {
    const py::dict d = py::isinstance<Probe>(probe) ? probe.cast<const Probe&>().to_dict() : probe.cast<py::dict>();
    change([&](py::list& probes) { probes.append(d); });
    return Probe(rig_, rig().probes.back().name);
  }
  void remove(const py::object& key) {
    const std::size_t index = index_of(rig(), name_at(key));
    change([&](py::list& probes) { probes.attr("pop")(index); });
  }

 private:
  const Rig& rig() const { return rig_.cast<const api::Rig&>().impl().rig; }

  std::string name_at(const py::object& key) const {
    if (py::isinstance<Probe>(key)) return key.cast<const Probe&>().name();
    if (py::isinstance<py::str>(key)) {
      const std::string name = py::str(key);
      if (!contains(name)) throw py::key_error("probe '" + name + "': not in the rig");
      return name;
    }
    py::ssize_t index = key.cast<py::ssize_t>();
    const auto n = py::ssize_t(size());
    if (index < 0) index += n;
    if (index < 0 || index >= n) throw py::index_error("probe index out of range");
    return rig().probes[std::size_t(index)].name;
  }

  template <typename Change>
  void change(Change&& edit) {
    api::Rig& rig = rig_.cast<api::Rig&>();
    py::dict whole = rig_dict(rig.impl().rig);
    py::list probes = whole["probes"];
    edit(probes);
    rig = rig_of(parse_dict(whole, rig.path()), rig.path());
  }

  py::object rig_;
};

constexpr const char* kProbeDoc =
    "One probe (rig.md): name, radius, strength, constraint_radius, its rest frame, and a pose or\n"
    "keys (a pose per frame). A probe of rig.probes edits that rig: each change is read back with\n"
    "the whole rig by the same parser as a file, so a bad value raises InputError naming the rig\n"
    "and key (\"rig: probes[1].radius: expected a number in [1e-15, 1e15], got -1\") and leaves\n"
    "the rig as it was. Probe(...) alone is checked the same way, named \"probe\".";

py::object probe_init_dict(const std::optional<std::string>& name, double radius, double strength,
                           const std::optional<double>& constraint_radius, const py::object& rest,
                           const py::object& pose, const py::object& keys) {
  py::dict d;
  if (name) d["name"] = *name;
  d["radius"] = radius;
  d["strength"] = strength;
  if (constraint_radius) d["constraint_radius"] = *constraint_radius;
  if (!rest.is_none()) d["rest"] = frame_value(rest, "rest");
  if (!pose.is_none()) d["pose"] = frame_value(pose, "pose");
  if (!keys.is_none()) {
    py::list list;
    for (const py::handle key : keys) {
      if (py::isinstance<py::dict>(key)) {
        list.append(key);
        continue;
      }
      const py::tuple pair = key.cast<py::tuple>();  // (frame, pose)
      py::dict k;
      k["frame"] = pair[0];
      k["pose"] = frame_value(pair[1], "keys");
      list.append(k);
    }
    d["keys"] = list;
  }
  return std::move(d);
}

}  // namespace

void bind_rig(py::module_& m) {
  py::class_<api::Rig> rig_class(m, "Rig", py::dynamic_attr(),
                                 "A rig (docs/rig.md), read and checked by the library's parser: probes, their\n"
                                 "poses or keys, weights. rig.probes edits it; to_dict/from_dict round-trip it.");
  py::class_<Probe>(m, "Probe", kProbeDoc)
      .def(py::init([](const std::optional<std::string>& name, double radius, double strength,
                       const std::optional<double>& constraint_radius, const py::object& rest, const py::object& pose,
                       const py::object& keys) {
             return Probe(probe_init_dict(name, radius, strength, constraint_radius, rest, pose, keys));
           }),
           py::arg("name") = py::none(), py::arg("radius") = 1.0, py::arg("strength") = 1.0,
           py::arg("constraint_radius") = py::none(), py::arg("rest") = py::none(), py::arg("pose") = py::none(),
           py::arg("keys") = py::none(),
           "A probe not yet in a rig (rig.probes.append adds a copy). rest, pose: a (4, 4) matrix (row\n"
           "by row, the frame itself) or a dict as rig.md has it ({'position': [...]},\n"
           "{'rotate': {'axis': [0, 0, 1], 'degrees': 90}, 'translate': [...]}); keys: a list of\n"
           "(frame, pose) or {'frame': f, 'pose': {...}}. name: by default probe<i> of its rig.")
      .def_static(
          "from_dict", [](const py::dict& d) { return Probe(d); }, py::arg("probe"),
          "A probe from its entry of a rig's \"probes\" (rig.md).")
      .def("to_dict", &Probe::to_dict,
           "The probe as a rig's \"probes\" entry: rest as a matrix, the pose or keys as given.")
      .def_property(
          "name", [](const Probe& p) { return p.spec().name; },
          [](Probe& p, const std::string& name) { p.edit([&](py::dict& d) { d["name"] = name; }); },
          "The probe's name, distinct in its rig.")
      .def_property(
          "radius", [](const Probe& p) { return p.spec().radius; },
          [](Probe& p, double v) { p.edit([&](py::dict& d) { d["radius"] = v; }); },
          "Radius of influence (weights at distance d fall off with d / radius).")
      .def_property(
          "strength", [](const Probe& p) { return p.spec().strength; },
          [](Probe& p, double v) { p.edit([&](py::dict& d) { d["strength"] = v; }); }, "Scales the probe's weight.")
      .def_property(
          "constraint_radius", [](const Probe& p) { return p.spec().constraint_radius; },
          [](Probe& p, const std::optional<double>& v) {
            p.edit([&](py::dict& d) {
              if (v) {
                d["constraint_radius"] = *v;
              } else if (d.contains("constraint_radius")) {
                PyDict_DelItemString(d.ptr(), "constraint_radius");
              }
            });
          },
          "The mesh deformer's constraint radius; None sets the default, radius / 2.")
      .def_property(
          "rest", [](const Probe& p) { return matrix_array(p.spec().rest); },
          [](Probe& p, const py::object& v) { p.edit([&](py::dict& d) { d["rest"] = frame_value(v, "rest"); }); },
          "The rest frame, a (4, 4) float64 matrix (a copy; assign to change it). Takes a matrix or\n"
          "rig.md's {'position': [...], 'axes': [...]}.")
      .def_property(
          "pose",
          [](const Probe& p) -> py::object {
            const ProbeSpec spec = p.spec();
            if (!spec.keys.empty()) return py::none();
            return pose_dict(spec.pose);
          },
          [](Probe& p, const py::object& v) {
            p.edit([&](py::dict& d) {
              if (d.contains("keys")) PyDict_DelItemString(d.ptr(), "keys");
              d["pose"] = frame_value(v, "pose");
            });
          },
          "The still pose as rig.md's dict ({'matrix': ...} or scale, rotate, translate); None for a\n"
          "keyed probe. Assigning a pose (a dict or a (4, 4) matrix) drops the keys.")
      .def_property(
          "keys",
          [](const Probe& p) {
            py::list keys;
            for (const Key& key : p.spec().keys) keys.append(py::make_tuple(key.frame, pose_dict(key.pose)));
            return keys;
          },
          [](Probe& p, const py::object& v) {
            p.edit([&](py::dict& d) {
              const py::dict made =
                  probe_init_dict(std::nullopt, 1.0, 1.0, std::nullopt, py::none(), py::none(), v).cast<py::dict>();
              if (d.contains("pose")) PyDict_DelItemString(d.ptr(), "pose");
              d["keys"] = made["keys"];
            });
          },
          "The keys, sorted by frame: a list of (frame, pose dict); empty for a still pose. Assign a\n"
          "list of (frame, pose) to replace them all.")
      .def(
          "set_key",
          [](Probe& p, double frame, const py::object& pose) {
            p.edit([&](py::dict& d) {
              d["keys"] = keys_with(d, frame, pose);
              if (d.contains("pose")) PyDict_DelItemString(d.ptr(), "pose");
            });
          },
          py::arg("frame"), py::arg("pose"),
          "Keys `pose` (a dict as rig.md's or a (4, 4) matrix) at `frame`, replacing a key there. A\n"
          "still probe becomes keyed (its pose dropped).")
      .def(
          "remove_key",
          [](Probe& p, double frame) {
            p.edit([&](py::dict& d) {
              py::list keys = keys_with(d, frame, py::none());
              if (keys.empty()) {
                PyDict_DelItemString(d.ptr(), "keys");
              } else {
                d["keys"] = keys;
              }
            });
          },
          py::arg("frame"),
          "Removes the key at `frame` (InputError where there is none); the last key removed leaves\n"
          "the rest pose.")
      .def_property_readonly("in_rig", &Probe::attached, "True for a probe of a rig's probes.")
      .def("__repr__", [](const Probe& p) {
        const ProbeSpec s = p.spec();
        return "<probedeform.Probe '" + s.name + "' radius " + std::string(py::str(py::float_(s.radius))) + ", " +
               (s.keys.empty() ? std::string("still") : std::to_string(s.keys.size()) + " keys") + ">";
      });

  py::class_<ProbeList>(m, "ProbeList",
                        "rig.probes: the rig's probes in file order, indexed by position or name. Iterating\n"
                        "gives Probe objects that edit the rig; append and remove change its probe list.")
      .def("__len__", &ProbeList::size)
      .def("__getitem__", &ProbeList::at, py::arg("key"), "A probe by index (negative from the end) or name.")
      .def("__delitem__", &ProbeList::remove, py::arg("key"))
      .def("__contains__", &ProbeList::contains, py::arg("name"))
      .def(
          "__iter__",
          [](const ProbeList& list) {
            py::list all;
            for (std::size_t i = 0; i < list.size(); ++i) all.append(list.at(py::int_(i)));
            return py::iter(all);
          },
          "The probes as they are now (removing one while iterating is safe).")
      .def("names", &ProbeList::names, "The probes' names, in order.")
      .def("append", &ProbeList::append, py::arg("probe"),
           "Adds a copy of a Probe (or a dict as rig.md's probe entry) at the end; returns the rig's own.\n"
           "InputError naming the rig for a doubled name or a bad value.")
      .def("remove", &ProbeList::remove, py::arg("probe"),
           "Removes a probe given by name, index or Probe; a rig keeps at least one (InputError).")
      .def("__repr__",
           [](const ProbeList& list) { return "<probedeform.ProbeList " + std::to_string(list.size()) + " probes>"; });

  rig_class
      .def_static("load", &api::load_rig, py::arg("path"),
                  "Reads and checks a rig file. Raises InputError naming the file and key for a malformed rig,\n"
                  "IoError for a missing one.")
      .def_static(
          "from_dict", [](const py::dict& rig, const std::string& name) { return rig_of(parse_dict(rig, name), name); },
          py::arg("rig"), py::arg("name") = "rig",
          "A rig from the dict its JSON file would hold (docs/rig.md), read by the same parser as a\n"
          "file; messages name it `name` (\"rig: probes[0].radius: ...\").")
      .def(
          "to_dict", [](const api::Rig& rig) { return rig_dict(rig.impl().rig); },
          "The rig as the parser read it, as a dict that Rig.from_dict reads back to the same rig:\n"
          "every setting written out (defaults included), rest frames as matrices, poses as given.\n"
          "Notes (\"_comment\") are not kept.")
      .def(
          "save",
          [](const api::Rig& rig, const std::string& path) {
            const py::object json = py::module_::import("json");
            const std::string text =
                std::string(py::str(json.attr("dumps")(rig_dict(rig.impl().rig), py::arg("indent") = 2))) + "\n";
            py::module_::import("pathlib").attr("Path")(path).attr("write_text")(text);
          },
          py::arg("path"), "Writes to_dict() as a rig file (JSON) at `path`.")
      .def(
          "copy", [](const api::Rig& rig) { return rig_of(rig.impl().rig, rig.path()); },
          "An independent copy (editing one leaves the other).")
      .def("__len__", &api::Rig::probe_count, "The number of probes.")
      .def_property_readonly("probe_count", &api::Rig::probe_count, "The number of probes.")
      .def_property_readonly("fps", &api::Rig::fps, "Frames per second (velocities).")
      .def_property_readonly(
          "blend", [](const api::Rig& rig) { return std::string(blend_mode_name(rig.impl().rig.blend)); },
          "The blend mode: 'lie', 'linear', ...")
      .def_property_readonly("path", &api::Rig::path, "The file it was read from, or the name given to from_dict.")
      .def_property_readonly(
          "probes", [](const py::object& self) { return ProbeList(self); },
          "The probes (a ProbeList): rig.probes[0].radius = 2, rig.probes['tip'].set_key(24, pose),\n"
          "rig.probes.append(Probe(...)), del rig.probes['base']. Deformers made before an edit keep\n"
          "the rig they were given.")
      .def_property_readonly(
          "frames",
          [](const api::Rig& rig) -> std::optional<std::pair<double, double>> {
            std::optional<std::pair<double, double>> range;
            for (const ProbeSpec& probe : rig.impl().rig.probes) {
              for (const Key& key : probe.keys) {
                if (!range) range.emplace(key.frame, key.frame);
                range->first = std::min(range->first, key.frame);
                range->second = std::max(range->second, key.frame);
              }
            }
            return range;
          },
          "(first, last) key frame of the rig, or None where no probe has keys (a still pose).")
      .def("__repr__", [](const api::Rig& rig) {
        return "<probedeform.Rig " + rig.path() + ": " + std::to_string(rig.probe_count()) + " probes>";
      });
}

}  // namespace probedeform::python
