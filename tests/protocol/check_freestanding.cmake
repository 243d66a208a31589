# protocol/ must build for the Rabbit (Dynamic C): freestanding C99, no heap, no libc beyond
# <stdint.h>, <stddef.h>, <string.h>, <math.h>. Checks
#  1. every #include in protocol/src and protocol/include/hoverlink is one of those or our own;
#  2. the undefined symbols of the static library (nm -u) are our own, <string.h> or <math.h>
#     functions, or instrumentation a sanitizer/fuzzer build adds; in particular no malloc,
#     calloc, realloc, free, printf, exit, operator new or __cxa_throw.
# cmake -DNM=<nm> -DLIB=<libhoverlink_protocol.a> -DSOURCES=<dir> -DHEADERS=<dir> -P check_freestanding.cmake
set(failures "")

file(GLOB files "${SOURCES}/*.c" "${SOURCES}/*.h" "${HEADERS}/*.h")
if(NOT files)
  message(FATAL_ERROR "no sources found under ${SOURCES} and ${HEADERS}")
endif()
foreach(f IN LISTS files)
  file(STRINGS "${f}" includes REGEX "^[ \t]*#[ \t]*include")
  foreach(line IN LISTS includes)
    if(NOT line MATCHES "^[ \t]*#[ \t]*include[ \t]*(<(stdint|stddef|string|math)\\.h>|\"hoverlink/[a-z_]+\\.h\")")
      list(APPEND failures "${f}: include not allowed: ${line}")
    endif()
  endforeach()
endforeach()

execute_process(COMMAND "${NM}" -u "${LIB}" OUTPUT_VARIABLE out RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "${NM} -u ${LIB} failed (${rc})")
endif()
string(REPLACE "\n" ";" lines "${out}")
set(checked 0)
foreach(line IN LISTS lines)
  if(NOT line MATCHES "^[ \t]+[Uw][ \t]+([^ \t]+)")
    continue()
  endif()
  set(sym "${CMAKE_MATCH_1}")
  math(EXPR checked "${checked} + 1")
  if(sym MATCHES "^(malloc|calloc|realloc|free|aligned_alloc|posix_memalign|printf|fprintf|sprintf|snprintf|vprintf|puts|putchar|fputs|fwrite|exit|_exit|abort|atexit|_Znwm|_Znam|_ZdlPv|_ZdaPv|__cxa_throw|__cxa_allocate_exception|__gxx_personality_v0)$"
     OR sym MATCHES "^_Z")
    list(APPEND failures "forbidden symbol referenced: ${sym}")
  elseif(sym MATCHES "^hl_"                                                   # our own
         OR sym MATCHES "^(memcpy|memmove|memset|memcmp|memchr|strlen|strcmp|strncmp)$"
         OR sym MATCHES "^(sin|cos|tan|asin|acos|atan|atan2|sqrt|fabs|floor|ceil|fmod|exp|log|pow|round|lround|trunc|copysign)f?$"
         OR sym MATCHES "^__(asan|ubsan|sanitizer|sancov|tsan|msan)_"              # sanitizer builds
         OR sym MATCHES "^__(start|stop)___sancov_"                              # clang coverage sections
         OR sym MATCHES "^(__stack_chk_fail|__stack_chk_guard|_GLOBAL_OFFSET_TABLE_)$")
    # allowed
  else()
    list(APPEND failures "symbol outside the freestanding set: ${sym}")
  endif()
endforeach()

if(failures)
  list(JOIN failures "\n  " text)
  message(FATAL_ERROR "protocol/ is not freestanding:\n  ${text}")
endif()
message(STATUS "freestanding: ${checked} undefined symbol references checked, includes checked in all sources")
