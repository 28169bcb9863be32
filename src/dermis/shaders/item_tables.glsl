// Item k of a lookup table (render/item_tables.py): per_item texels side by side, as many items a row as
// the texture's width holds; texel i of the item.
ivec2 table_texel(int index, int width, int per_item, int i) {
    int per_row = width / per_item;
    return ivec2((index % per_row) * per_item + i, index / per_row);
}
