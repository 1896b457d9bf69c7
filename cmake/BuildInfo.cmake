# Run at every build (cmake -DSOURCE=... -DOUT=... -P BuildInfo.cmake): writes OUT, a Python
# module naming the source's commit (`git describe`), so that every results folder says which
# engine made it (py/healdem/results.py, version()). The file changes only when the commit does.
execute_process(COMMAND git -C "${SOURCE}" describe --always --dirty --tags
                OUTPUT_VARIABLE described OUTPUT_STRIP_TRAILING_WHITESPACE RESULT_VARIABLE status ERROR_QUIET)
if(NOT status EQUAL 0 OR described STREQUAL "")
  set(described "unknown")  # a source without its git history (an exported tree)
endif()
file(WRITE "${OUT}.tmp" "\"\"\"Written by the build (cmake/BuildInfo.cmake): the commit it was built from.\"\"\"\nCOMMIT = \"${described}\"\n")
file(COPY_FILE "${OUT}.tmp" "${OUT}" ONLY_IF_DIFFERENT)
file(REMOVE "${OUT}.tmp")
