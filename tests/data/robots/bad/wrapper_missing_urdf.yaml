# The URDF it points at does not exist.
urdf: nowhere.urdf
