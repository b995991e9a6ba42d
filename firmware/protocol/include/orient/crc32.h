/* SPDX-License-Identifier: MIT */
/*
 * crc32.h - CRC-32 (IEEE 802.3 / zlib: reflected, polynomial 0xEDB88320, init and final xor 0xFFFFFFFF).
 * orient_crc32(0, data, n) == zlib.crc32(data); pass a previous result as crc to continue over more data.
 */
#ifndef ORIENT_CRC32_H
#define ORIENT_CRC32_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

uint32_t orient_crc32(uint32_t crc, const uint8_t *data, size_t n);

#ifdef __cplusplus
}
#endif

#endif
