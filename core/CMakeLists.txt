# One folder per module, each one library target (sv_<module>), in data-flow order:
# util -> scene -> synth / vgg -> geometry -> transfer -> matching -> mesh -> plan -> render -> codec
# -> pipeline -> eval.
foreach(module IN ITEMS util scene synth vgg geometry transfer matching plan mesh render codec
                       pipeline eval)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${module}/CMakeLists.txt)
    add_subdirectory(${module})
  endif()
endforeach()
# On top of the pipeline: view specifications -> seeds documents (views), camera paths -> MP4
# fly-bys (movie).
foreach(module IN ITEMS views movie)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${module}/CMakeLists.txt)
    add_subdirectory(${module})
  endif()
endforeach()
# Importers of scenes from other sources (issue 15): COLMAP sparse models, plain photographs.
foreach(module IN ITEMS colmap photos)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${module}/CMakeLists.txt)
    add_subdirectory(${module})
  endif()
endforeach()
