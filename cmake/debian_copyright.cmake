# Writes OUT, the Debian machine-readable copyright file
# (https://www.debian.org/doc/packaging-manuals/copyright-format/1.0/) of the
# package, from the top-level LICENSE (BSD-2-Clause): the license text after
# its copyright lines, each line indented by one space, blank lines as " .".
#   cmake -DLICENSE=LICENSE -DOUT=copyright -P debian_copyright.cmake
file(READ "${LICENSE}" text)
string(FIND "${text}" "All rights reserved." at)
if(at LESS 0)
  message(FATAL_ERROR "${LICENSE}: expected the BSD-2-Clause text with 'All rights reserved.'")
endif()
string(SUBSTRING "${text}" ${at} -1 body)
string(REGEX REPLACE "^All rights reserved\\.\n+" "" body "${body}")
string(REGEX REPLACE "\n+$" "" body "${body}")
string(REPLACE "\n\n" "\n.\n" body "${body}")
string(REPLACE "\n" "\n " body "${body}")
file(WRITE "${OUT}" "Format: https://www.debian.org/doc/packaging-manuals/copyright-format/1.0/
Upstream-Name: pbrtfilm
Comment: contrib/pbrt-v3 and contrib/pbrt-v4 in the source (not in this
 package) hold patches to pbrt, which stay under pbrt's own licenses
 (Matt Pharr, Wenzel Jakob, Greg Humphreys): BSD-2-Clause for pbrt-v3.

Files: *
Copyright: 2026 the pbrtfilm developers
License: BSD-2-Clause
 ${body}
")
