# write_if_changed(<file> <content>): writes only when the content differs, so that a generated
# source does not trigger a rebuild when nothing changed. Used by the script-mode generators
# (WriteGitRevision.cmake, WritePreparationFingerprint.cmake).
function(write_if_changed out content)
  set(old "")
  if(EXISTS ${out})
    file(READ ${out} old)
  endif()
  if(NOT old STREQUAL content)
    file(WRITE ${out} "${content}")
  endif()
endfunction()
