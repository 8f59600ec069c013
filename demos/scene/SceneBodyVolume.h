#ifndef BULLETFEM_DEMOS_SCENE_BODY_VOLUME_H
#define BULLETFEM_DEMOS_SCENE_BODY_VOLUME_H

class btFemBody;

/// Current volume / rest volume of a body, in double throughout. btFemBody::getVolume and
/// getRestVolume return btScalar: in the float build each is rounded to 6e-8, so their ratio
/// carries ~1e-7 of rounding, as large as the volume constraint's whole error.
double bodyVolumeRatio(const btFemBody& body);

#endif
