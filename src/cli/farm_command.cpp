#include "cli/farm_command.hpp"

#include <sys/wait.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <sstream>
#include <system_error>

#include "cli/frame_parts.hpp"
#include "pipeline/frame_pattern.hpp"
#include "util/atomic_file.hpp"
#include "util/error.hpp"

namespace probedeform {

namespace fs = std::filesystem;

namespace {

// `text` as one shell word.
std::string quoted(const std::string& text) {
  std::string word = "'";
  for (const char c : text) word += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return word + "'";
}

// `text` as one argument of an #SBATCH line. sbatch reads those lines itself, not a shell: it
// splits them at blanks, strips quotes (single or double), takes a backslash as an escape and
// an unquoted '#' as the start of a comment. Plain text is written as it is.
std::string sbatch_word(const std::string& text) {
  const bool plain = !text.empty() && std::all_of(text.begin(), text.end(), [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || std::strchr("/._-+=:,@%", c) != nullptr;
  });
  if (plain) return text;
  std::string word = "\"";
  for (const char c : text) {
    if (c == '"' || c == '\\') word += '\\';
    word += c;
  }
  return word + "\"";
}

// A folder in sbatch's --output: '%' starts one of its file name patterns (%A, %a, %j), so a
// '%' of the path itself is written "%%".
std::string sbatch_folder(const fs::path& folder) {
  std::string text;
  for (const char c : folder.string()) text += c == '%' ? std::string("%%") : std::string(1, c);
  return text + "/";
}

// An #SBATCH line of `option` with `value`.
std::string sbatch_line(const std::string& option, const std::string& value) {
  return "#SBATCH " + sbatch_word(option + "=" + value) + "\n";
}

// Paths go into #SBATCH lines and shell words; a line break would end either.
void check_path(const std::string& option, const std::string& path) {
  if (path.find('\n') != std::string::npos)
    throw InputError(option + ": a path with a line break cannot go into a job script");
}

struct FarmPaths {
  fs::path dir, array_script, check_script, manifests, logs, merged;
};

FarmPaths farm_paths(const FarmOptions& options) {
  FarmPaths paths;
  paths.dir = options.dir ? fs::path(*options.dir) : fs::path(options.output).parent_path() / "farm";
  paths.dir = fs::absolute(paths.dir).lexically_normal();
  paths.array_script = paths.dir / "array.sbatch";
  paths.check_script = paths.dir / "check.sbatch";
  paths.manifests = paths.dir / "manifests";
  paths.logs = paths.dir / "logs";
  paths.merged = paths.dir / "manifest.json";
  return paths;
}

std::string resources(const FarmOptions& options) {
  std::string lines;
  if (options.partition) lines += sbatch_line("--partition", *options.partition);
  if (options.time) lines += sbatch_line("--time", *options.time);
  return lines;
}

// `jobs`: the frames, or the parts of split frames, that the chunks divide.
std::string array_script(const FarmOptions& options, const FarmPaths& paths, const std::string& exe, std::size_t jobs) {
  std::ostringstream s;
  s << "#!/bin/bash\n"
    << "# Written by `probedeform farm slurm`: task I (0 to " << options.tasks - 1 << ") deforms chunk I of "
    << options.tasks << " of frames " << options.frames << " (" << jobs
    << (FramePattern(options.input).has_part() ? " frame parts" : " frames") << ").\n"
    << "# Exit status of a task: 0 done; 2 bad input (retrying will not help); 3 a fault of the\n"
    << "# environment (retry: submit this script again; frames already complete are skipped);\n"
    << "# 143 cancelled by SIGTERM (scancel, a time limit): its manifest says which frames, and a\n"
    << "# resubmission redoes them.\n"
    << "#SBATCH --job-name=probedeform\n"
    << "#SBATCH --array=0-" << options.tasks - 1 << "\n"
    << sbatch_line("--chdir", fs::current_path().string())
    << sbatch_line("--output", sbatch_folder(paths.logs) + "task-%A_%a.out");
  if (options.cpus) s << "#SBATCH --cpus-per-task=" << *options.cpus << "\n";
  if (options.mem) s << sbatch_line("--mem", *options.mem);
  s << resources(options);
  s << "exec " << quoted(exe) << " deform " << quoted(options.rig) << ' ' << quoted(options.input) << " -o "
    << quoted(options.output) << " --frames " << quoted(options.frames);
  if (options.backend) s << " --backend " << quoted(*options.backend);
  s << " --chunk \"$SLURM_ARRAY_TASK_ID/" << options.tasks << "\" --skip-existing --manifest "
    << quoted((paths.manifests / "task-").string()) << "\"$SLURM_ARRAY_TASK_ID\".json\n";
  return s.str();
}

std::string check_script(const FarmOptions& options, const FarmPaths& paths, const std::string& exe) {
  std::ostringstream s;
  s << "#!/bin/bash\n"
    << "# Written by `probedeform farm slurm`: after every task of the array, however it ended,\n"
    << "# joins their manifests and checks that frames " << options.frames << " are all on disk as recorded\n"
    << "# (exit 2 naming the first frame that is not).\n"
    << "#SBATCH --job-name=probedeform-check\n"
    << sbatch_line("--chdir", fs::current_path().string())
    << sbatch_line("--output", sbatch_folder(paths.logs) + "check-%j.out") << resources(options)
    << "shopt -s nullglob\n"
    << quoted(exe) << " manifest merge " << quoted(paths.merged.string()) << ' '
    << quoted((paths.manifests / "task-").string()) << "*.json || exit\n"
    << "exec " << quoted(exe) << " manifest check " << quoted(paths.merged.string()) << " --frames "
    << quoted(options.frames) << "\n";
  return s.str();
}

// Runs `command`, returning what it printed (stdout and stderr) and its exit status.
std::pair<std::string, int> run_command(const std::string& command) {
  FILE* pipe = popen((command + " 2>&1").c_str(), "r");
  if (!pipe) throw EnvironmentError("sbatch: cannot run: " + std::string(std::strerror(errno)));
  std::string text;
  char buffer[512];
  while (std::fgets(buffer, sizeof buffer, pipe)) text += buffer;
  const int raw = pclose(pipe);
  return {text, WIFEXITED(raw) ? WEXITSTATUS(raw) : 128};
}

// Submits `script` with sbatch (`dependency`: an --dependency condition); returns the job id.
std::string submit(const fs::path& script, const std::string& dependency) {
  const std::string command =
      "sbatch --parsable" + (dependency.empty() ? "" : " --dependency=" + dependency) + " " + quoted(script.string());
  auto [text, status] = run_command(command);
  while (!text.empty() && (text.back() == '\n' || text.back() == '\r')) text.pop_back();
  if (status == 127) throw EnvironmentError("sbatch: not found: is this a Slurm submit host?");
  const std::string id = text.substr(0, text.find(';'));  // "ID" or "ID;cluster"
  if (status != 0 || id.empty() || id.find_first_not_of("0123456789") != std::string::npos) {
    const std::string last_line =
        text.substr(text.find_last_of('\n') == std::string::npos ? 0 : text.find_last_of('\n') + 1);
    throw EnvironmentError(script.string() + ": sbatch failed (exit " + std::to_string(status) + "): " + last_line);
  }
  return id;
}

}  // namespace

CLI::App* add_farm_command(CLI::App& app, FarmOptions& options) {
  auto* farm = app.add_subcommand("farm", "Hand a frame range to a render farm's scheduler (docs/farm.md)");
  farm->require_subcommand(1);
  auto* slurm = farm->add_subcommand(
      "slurm", "Write (and with --submit, submit) a Slurm job array deforming the frames in chunks, and a check job");
  slurm->add_option("rig", options.rig, "Rig file (JSON, docs/rig.md)")->required();
  slurm->add_option("input", options.input, "Input sequence (#### or $F4 for the frame)")->required();
  slurm->add_option("-o,--output", options.output, "Output sequence")->required();
  slurm->add_option("--frames", options.frames, "Frames A-B[:STEP]")->required();
  slurm->add_option("--tasks", options.tasks, "Array tasks: each deforms one contiguous chunk of the frames")
      ->required()
      ->check(CLI::PositiveNumber);
  slurm->add_option("--partition", options.partition, "sbatch --partition");
  slurm->add_option("--cpus", options.cpus, "sbatch --cpus-per-task")->check(CLI::PositiveNumber);
  slurm->add_option("--mem", options.mem, "sbatch --mem of each task (4G, 2000M)");
  slurm->add_option("--time", options.time, "sbatch --time of each task");
  slurm->add_option("--backend", options.backend, "deform --backend of the tasks");
  slurm->add_option("--dir", options.dir, "Folder of the scripts, logs and manifests (default: OUTPUT's folder/farm)");
  slurm->add_option("--executable", options.executable, "probedeform as the tasks run it (default: this one)");
  slurm->add_flag("--submit", options.submit, "Submit with sbatch, and print the array's and the check's job ids");
  return farm;
}

int run_farm(const FarmOptions& options, std::ostream& out, std::ostream& log) {
  for (const auto& [option, path] : {std::pair{"RIG", options.rig}, {"INPUT", options.input}, {"-o", options.output}}) {
    check_path(option, path);
  }
  if (options.dir) check_path("--dir", *options.dir);
  const std::vector<int> frames = parse_frame_range(options.frames).frames();
  const FramePattern input(options.input), output(options.output);
  if (!input.is_sequence())
    throw InputError(options.input + ": a farm job needs a sequence (#### or $F4 for the frame)");
  if (!output.is_sequence()) throw InputError("-o: " + options.output + ": a farm job needs a sequence (#### or $F4)");
  std::error_code error;
  if (!fs::is_regular_file(options.rig, error)) throw IoError(options.rig + ": cannot open: no such file");
  if (input.has_part() != output.has_part()) {
    throw InputError("-o: " + options.output + ": '*' (the part of a split frame) must be in both INPUT and -o");
  }
  // A split frame is one job a part (cli/frame_parts.hpp), and every frame must have the same parts.
  std::size_t jobs = frames.size();
  if (input.has_part()) {
    jobs *= common_parts(input, std::vector<double>(frames.begin(), frames.end())).size();
  } else {
    for (const int frame : frames) {
      const std::string path = input.path_for(frame);
      if (!fs::exists(path, error))
        throw IoError(path + ": cannot open: no such file (frame " + std::to_string(frame) + ")");
    }
  }
  const fs::path output_dir = fs::path(options.output).parent_path();
  if (!output_dir.empty() && !fs::is_directory(output_dir, error)) {
    throw InputError("-o: " + output_dir.string() + ": no such folder");
  }
  const std::string exe = options.executable.empty() ? fs::read_symlink("/proc/self/exe").string() : options.executable;
  const FarmPaths paths = farm_paths(options);
  for (const fs::path& dir : {paths.dir, paths.manifests, paths.logs}) {
    fs::create_directories(dir, error);
    if (error) throw_system_error(dir.string(), "cannot create the folder", error.value());
  }
  write_file_atomically(paths.array_script, [&](std::ostream& s) { s << array_script(options, paths, exe, jobs); });
  write_file_atomically(paths.check_script, [&](std::ostream& s) { s << check_script(options, paths, exe); });
  const char* units = input.has_part() ? " frame parts" : " frames";
  if (options.tasks > jobs) {
    log << "probedeform: note: " << options.tasks << " tasks for " << jobs << units << ": " << options.tasks - jobs
        << " of them have none\n";
  }
  if (!options.submit) {
    out << "probedeform: wrote " << paths.array_script.string() << " (" << options.tasks << " tasks, " << jobs << units
        << ") and " << paths.check_script.string() << "; submit them with\n"
        << "  jid=$(sbatch --parsable " << quoted(paths.array_script.string())
        << ") && sbatch --dependency=afterany:$jid " << quoted(paths.check_script.string()) << '\n';
    return 0;
  }
  const std::string array_id = submit(paths.array_script, "");
  const std::string check_id = submit(paths.check_script, "afterany:" + array_id);
  log << "probedeform: note: submitted job array " << array_id << " (tasks 0-" << options.tasks - 1
      << ") and check job " << check_id << " after it; logs in " << paths.logs.string() << '\n';
  out << array_id << ' ' << check_id << '\n';
  return 0;
}

}  // namespace probedeform
