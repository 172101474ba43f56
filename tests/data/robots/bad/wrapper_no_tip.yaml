# tip_link names a link the URDF does not have.
urdf: ../puma560.urdf
tip_link: hand
