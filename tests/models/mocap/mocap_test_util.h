// Shared helpers for the mocap tests: where the CMU data lives and a tiny ASF.
#ifndef STYLEMOTION_TESTS_MODELS_MOCAP_MOCAP_TEST_UTIL_H_
#define STYLEMOTION_TESTS_MODELS_MOCAP_MOCAP_TEST_UTIL_H_

#include <cstdlib>
#include <string>

namespace stylemotion::mocap::testing {

// The CMU subject 105 folder from STYLEMOTION_DATA_DIR (set by ctest), or ""
// when unset. Callers fail (never skip) on "".
inline std::string DataDir() {
  const char* dir = std::getenv("STYLEMOTION_DATA_DIR");
  return dir == nullptr ? std::string() : std::string(dir);
}

inline std::string DataPath(const std::string& file) {
  return DataDir() + "/" + file;
}

// A 4-bone skeleton in the CMU layout (CRLF added by tests where needed):
// root -> hip (no dof) -> thigh (rx ry rz, axis 0 0 20) -> shin (rx), and
// root -> back (rx ry rz).
inline const char* kMiniAsf = R"(# test skeleton
:version 1.10
:name mini
:units
  mass 1.0
  length 0.45
  angle deg
:documentation
   hand written for tests
:root
   order TX TY TZ RX RY RZ
   axis XYZ
   position 0 0 0
   orientation 0 0 0
:bonedata
  begin
     id 1
     name hip
     direction 1 0 0
     length 2
     axis 0 0 0  XYZ
  end
  begin
     id 2
     name thigh
     direction 0 -1 0
     length 6
     axis 0 0 20  XYZ
    dof rx ry rz
    limits (-160.0 20.0)
           (-70.0 70.0)
           (-60.0 70.0)
  end
  begin
     id 3
     name shin
     direction 0 -1 0
     length 6.5
     axis 0 0 20  XYZ
    dof rx
    limits (-10.0 170.0)
  end
  begin
     id 4
     name back
     direction 0 1 0
     length 3
     axis 0 0 0  XYZ
    dof rx ry rz
    limits (-20 20) (-30 30)
           (-40 40)
  end
:hierarchy
  begin
    root hip back
    hip thigh
    thigh shin
  end
)";

}  // namespace stylemotion::mocap::testing

#endif  // STYLEMOTION_TESTS_MODELS_MOCAP_MOCAP_TEST_UTIL_H_
