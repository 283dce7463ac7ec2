// core: what the binary was built from (generated at build time by cmake/git_describe.cmake).
#pragma once

namespace isph::build
{

/// `git describe --always --dirty --tags` of the source tree when the binary was built.
const char* git_describe();

} // namespace isph::build
