#pragma once
// Crossing-order policies written in Python (docs/design.md §16): the policy
// registry's entry "python" (python:MODULE.FUNCTION[,timeout_s=S]), whose
// PrecedencePolicy takes the GIL at each coordinated phase, hands the
// callable the snapshot as NumPy arrays and checks the indices it returns.
// A static library of the Python module and of the intman program (which
// embeds the interpreter, started at the first python policy); it links no
// libpython itself. The controller knows nothing of it: the composition root
// adds the entry (AddBuiltinPolicy).
#include <csignal>
#include <memory>
#include <string>

#include "intman/policy_registry.hpp"
#include "util/input_error.hpp"

struct _object;  // PyObject (Python.h), kept out of the header
namespace pybind11 {
class module_;
}

namespace intman::python {

// The entry "python". Making a policy imports MODULE and takes FUNCTION from
// it (a class is instantiated once, with no arguments); an object given from
// Python (RegisterPolicyObject) is found by its label first. Starts the
// interpreter when none runs (the intman program): the current directory
// first on sys.path, Python's signal handlers not installed (intman's stay).
// `interrupted` (the program's SIGINT flag; null: none) ends a call that
// runs when it is set, as an interrupt of the run.
PolicyEntry PythonPolicyEntry(const volatile std::sig_atomic_t* interrupted = nullptr);

// A phase the Python policy failed at, or its callable that could not be
// made: one line naming the policy (and the phase). An InputError, so that
// `intman run` prints it and exits 2; the Python module raises it as
// TypeError (type) or intman.InputError, from the policy's own exception
// (cause) where it raised one.
class PythonPolicyError : public InputError {
 public:
  enum class Kind { kValue, kType };
  // `cause`: the Python exception it came from (a new reference, taken
  // over; null: none), released with the GIL when the last copy goes.
  PythonPolicyError(const std::string& message, Kind kind, _object* cause = nullptr);
  Kind kind() const { return kind_; }
  _object* cause() const { return cause_.get(); }  // borrowed, or null

 private:
  Kind kind_;
  std::shared_ptr<_object> cause_;
};

// intman.run(policy=obj) and intman.compare(policies=[obj]): `obj` (a
// callable, a class or an object with precedence()) under the label
// "python:" + its qualified name ("#2", "#3", ... when another object holds
// that label), which a spec names until ForgetPolicyObject. With the GIL.
std::string RegisterPolicyObject(_object* object);
void ForgetPolicyObject(const std::string& label);

// The module's side (module.cpp): the entry added, PythonPolicyError raised
// as TypeError or intman.InputError from its cause, _register_policy,
// _forget_policy and feature_names(). After the module's exceptions.
void BindPythonPolicies(pybind11::module_& m);

}  // namespace intman::python
