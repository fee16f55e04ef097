# core/model: the generic hierarchical head model of thesis §2.3 (base face, mouth, eye parts,
# eye globes, teeth) as plain data with named landmarks: validation, scaling, its JSON
# description, and the procedural construction of the generic model shipped in resources/.
# File I/O of the meshes goes through mesh/ (OpenMesh), which core must not depend on.
thead_core_library(model
  SOURCES src/HeadModel.cpp src/GenericHead.cpp src/MaskContours.cpp
  PUBLIC_DEPS thead::base thead::geometry
  PRIVATE_DEPS nlohmann_json::nlohmann_json)
