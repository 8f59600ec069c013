# The README's "Use BulletFEM in your Bullet application" example as a project: every block
# between "<!-- snippet: FILE -->" and the next fenced code block's end is FILE, verbatim, so
# the test builds exactly what the README shows.

# The first fenced code block after `marker` in `text`.
function(readme_fenced_block text marker out_var)
  string(FIND "${text}" "${marker}" at)
  if(at EQUAL -1)
    message(FATAL_ERROR "README.md has no '${marker}'")
  endif()
  string(SUBSTRING "${text}" ${at} -1 rest)
  string(FIND "${rest}" "```" open)
  string(SUBSTRING "${rest}" ${open} -1 rest)
  string(FIND "${rest}" "\n" end_of_fence)
  math(EXPR start "${end_of_fence} + 1")
  string(SUBSTRING "${rest}" ${start} -1 rest)
  string(FIND "${rest}" "```" close)
  if(open EQUAL -1 OR close EQUAL -1)
    message(FATAL_ERROR "README.md: no fenced code block after '${marker}'")
  endif()
  string(SUBSTRING "${rest}" 0 ${close} code)
  set(${out_var} "${code}" PARENT_SCOPE)
endfunction()

function(readme_snippet_project readme folder)
  file(READ "${readme}" text)
  foreach(name IN ITEMS CMakeLists.txt main.cpp)
    readme_fenced_block("${text}" "<!-- snippet: ${name} -->" code)
    file(WRITE "${folder}/${name}" "${code}")
  endforeach()
endfunction()
