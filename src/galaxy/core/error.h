#pragma once
// The project's one exception family. Library code never terminates the process; it throws one of
// these, and the tools catch at main, print "galaxyvdb <cmd>: <what>" and return non-zero.
#include <stdexcept>
#include <string>

namespace galaxy {

/// Base of every error the library throws deliberately.
class Error : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

/// A file could not be read or written, or is not what it claims to be. The message names the file.
class IoError : public Error {
public:
    IoError(const std::string& path, const std::string& what);
    const std::string& path() const { return mPath; }
private:
    std::string mPath;
};

/// A parameter or an input value is out of its valid range (e.g. albedo outside (0, 1]).
class InputError : public Error {
public:
    using Error::Error;
};

/// Long work stopped on request (e.g. Ctrl-C); whatever it was writing has been removed.
/// Stopped on request (Ctrl-C, SIGTERM): the message says what was kept. The tools exit 130 for it.
class Cancelled : public Error {
public:
    explicit Cancelled(const std::string& what = "interrupted; no output written") : Error(what) {}
};

} // namespace galaxy
