// Being written: see core/include/core/mesh.h
