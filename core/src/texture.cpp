// Being written: see core/include/core/texture.h
