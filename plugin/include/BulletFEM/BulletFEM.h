#ifndef BULLET_FEM_H
#define BULLET_FEM_H

/// Umbrella header: the whole BulletFEM plugin.
#include "btFemError.h"
#include "btFemMaterial.h"
#include "btFemTetMesh.h"
#include "btFemSharedSettings.h"
#include "btFemSolverSettings.h"
#include "btFemBody.h"
#include "btFemCollisionShape.h"
#include "btFemContactSettings.h"
#include "btFemPenetration.h"
#include "btFemDynamicsWorld.h"
#include "btFemFault.h"
// Mesh I/O (issue 5)
#include "btFemMeshLoadReport.h"
#include "btFemMeshQuality.h"
#include "btFemMeshWriter.h"
#include "btFemSurfaceMesh.h"
#include "btFemIsosurfaceStuffing.h"
#include "btFemSkin.h"
#include "btFemVtkFrame.h"
#include "btFemVtkWriter.h"

#endif
