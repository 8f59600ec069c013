#ifndef BULLETFEM_DEMOS_SCENE_RIGID_BODY_LOADER_H
#define BULLETFEM_DEMOS_SCENE_RIGID_BODY_LOADER_H

#include "JsonReader.h"
#include "SceneDescription.h"

/// One element of `rigid_bodies` (docs/scene-format.md), every key checked.
SceneRigidBody readRigidBody(JsonReader r);

#endif
