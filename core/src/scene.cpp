// Being written: see core/include/core/scene.h
